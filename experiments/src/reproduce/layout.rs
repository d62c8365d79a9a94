//! Where each unit's run directory lives in a reproduce directory, and the directory's manifest
//! (`reproduce.json`): created once, then checked against every later command.

use super::ReproduceConfig;
use super::unit::{Unit, plan};
use anyhow::{Context, Result, bail};
use baselines::{AgentSpec, LabeledSpec};
use dlc::config::Method;
use std::path::{Path, PathBuf};

pub(super) fn train_dir(root: &Path, method: Method, replicate: u64) -> PathBuf {
    root.join("train")
        .join(format!("{}-s{replicate}", method.name()))
}

/// A method's checkpoint after `stage` training races, as a harness agent labelled by the method.
pub(super) fn checkpoint_agent(
    root: &Path,
    method: Method,
    replicate: u64,
    stage: usize,
) -> LabeledSpec {
    LabeledSpec {
        label: method.name().into(),
        spec: AgentSpec {
            name: "checkpoint".into(),
            arg: Some(format!(
                "{}@{stage}",
                train_dir(root, method, replicate).display()
            )),
        },
    }
}

/// `tournament/s<k>/stage-<N>` or `single/<method>/s<k>/stage-<N>`.
pub(super) fn stage_dir(base: PathBuf, replicate: u64, stage: usize) -> PathBuf {
    base.join(format!("s{replicate}"))
        .join(format!("stage-{stage:05}"))
}

/// The run directory a unit writes (none for the report).
pub(super) fn unit_dir(root: &Path, unit: &Unit) -> Option<PathBuf> {
    match unit {
        Unit::Train { method, replicate } => Some(train_dir(root, *method, *replicate)),
        Unit::Tournament { replicate, stage } => {
            Some(stage_dir(root.join("tournament"), *replicate, *stage))
        }
        Unit::Single {
            method,
            replicate,
            stage,
        } => Some(stage_dir(
            root.join("single").join(method.name()),
            *replicate,
            *stage,
        )),
        Unit::References { replicate } => {
            Some(root.join("references").join(format!("s{replicate}")))
        }
        Unit::StageReferences { replicate, stage } => {
            Some(stage_dir(root.join("references"), *replicate, *stage))
        }
        Unit::Report => None,
    }
}

/// The ids of the plan's units that have not started (no run directory): the report of a partly run
/// experiment names them, since a seed that never ran leaves no trace for the report to miss.
pub fn not_started(root: &Path, cfg: &ReproduceConfig) -> Vec<String> {
    plan(cfg)
        .iter()
        .filter(|u| unit_dir(root, u).is_some_and(|d| !d.exists()))
        .map(Unit::id)
        .collect()
}

/// Creates the directory or checks that it holds this same experiment.
pub fn open(root: &Path, cfg: &ReproduceConfig) -> Result<()> {
    let manifest = root.join("reproduce.json");
    if let Some(old) =
        foundation::files::read_manifest::<ReproduceConfig>(&manifest, "reproduce manifest")?
    {
        if old != *cfg {
            // Same trainings, other evaluations or seed count: say how to keep the hours of
            // training. A training's config is `train` with a seed derived from the master seed.
            let keep = if old.train == cfg.train && old.master_seed == cfg.master_seed {
                format!(
                    ". Its trainings are this experiment's: copy {} into a new --out and rerun \
                     there, and they resume as finished",
                    root.join("train").display()
                )
            } else {
                String::new()
            };
            bail!(
                "{} holds a different experiment (preset {}, master seed {}; it differs in {}); \
                 use another --out or the same settings{keep}",
                root.display(),
                old.preset,
                old.master_seed,
                differing_fields(&old, cfg)
            );
        }
        return Ok(());
    }
    // `slurm/`: scripts/slurm/reproduce.sh makes it for its logs before the first unit runs.
    foundation::files::ensure_ours(root, "reproduce.json", "reproduce experiment", &["slurm"])?;
    std::fs::create_dir_all(root).with_context(|| format!("creating {}", root.display()))?;
    foundation::files::write_manifest(&manifest, cfg)
}

/// Where two experiments' configs differ (`train.races: 60 → 500, …`).
fn differing_fields(a: &ReproduceConfig, b: &ReproduceConfig) -> String {
    let json = |c: &ReproduceConfig| serde_json::to_value(c).expect("a config serialises");
    foundation::files::describe_changes(&json(a), &json(b))
}
