//! Running one unit: a training, a stage tournament, a single-agent evaluation or the references,
//! each into its own run directory, summarised as it finishes.

use super::ReproduceConfig;
use super::layout::{checkpoint_agent, not_started, unit_dir};
use super::unit::Unit;
use crate::report::{self, REFERENCES};
use anyhow::{Context, Result};
use arena::run_dir::RunConfig;
use arena::{eval, tournament};
use baselines::LabeledSpec;
use baselines::Registry;
use dlc::config::Method;
use foundation::seeds;
use std::path::Path;

fn meta(
    cfg: &ReproduceConfig,
    replicate: u64,
    stage: usize,
) -> std::collections::BTreeMap<String, String> {
    [
        ("preset", cfg.preset.clone()),
        ("replicate", format!("s{replicate}")),
        ("stage", stage.to_string()),
        ("baseline", "individual".into()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// The round robin of a stage's three checkpoints. Paired design: the same tracks for every
/// pairing and stage of a replicate.
fn stage_tournament(root: &Path, cfg: &ReproduceConfig, replicate: u64, stage: usize) -> RunConfig {
    let agents = Method::ALL
        .iter()
        .map(|m| checkpoint_agent(root, *m, replicate, stage))
        .collect();
    let seed = seeds::tournament(cfg.master_seed, replicate);
    let mut rc = RunConfig::tournament(agents, cfg.races_per_pairing, seed);
    rc.max_steps = cfg.max_steps;
    rc.meta = meta(cfg, replicate, stage);
    rc
}

/// The meta of a references unit's runs: no `stage` (they are levels, not points of a curve) and
/// `reference`, which the report reads them by.
fn reference_meta(
    cfg: &ReproduceConfig,
    replicate: u64,
    what: &str,
) -> std::collections::BTreeMap<String, String> {
    [
        ("preset", cfg.preset.clone()),
        ("replicate", format!("s{replicate}")),
        ("reference", what.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// Runs one unit (idempotent: a finished unit is skipped, an interrupted one resumes).
pub fn run_unit(
    root: &Path,
    cfg: &ReproduceConfig,
    unit: &Unit,
    registry: &Registry,
    progress: bool,
) -> Result<()> {
    match unit {
        Unit::Train { method, replicate } => {
            let tc = cfg.train_config(*method, *replicate);
            let out = unit_dir(root, unit).expect("a train unit has a directory");
            let mut opts = dlc::train_loop::TrainOptions::new(&out);
            opts.progress = progress;
            let s = dlc::commands::train_command(&tc, &mut opts)
                .with_context(|| format!("unit {}", unit.id()))?;
            // The evaluations act from the stage weights; the replay and optimiser state go.
            if s.races_done == tc.races {
                dlc::train_loop::prune(&out, &tc).with_context(|| format!("unit {}", unit.id()))?;
            }
            if s.races_run == 0 {
                eprintln!("{}: already done ({} races)", unit.id(), s.races_done);
            } else {
                eprintln!(
                    "{}: {} races, {} env steps, {} train steps",
                    unit.id(),
                    s.races_done,
                    s.env_steps,
                    s.train_steps
                );
            }
        }
        Unit::Tournament { replicate, stage } => {
            let rc = stage_tournament(root, cfg, *replicate, *stage);
            let dir = unit_dir(root, unit).expect("a tournament unit has a directory");
            let o = run_and_summarise(unit, &rc, &dir, registry, progress)?;
            say_if_resumed(unit, &[o]);
        }
        Unit::StageReferences { replicate, stage } => {
            // The stage's tournament with the references added as challengers of its field.
            let mut rc = stage_tournament(root, cfg, *replicate, *stage);
            rc.field = Some(rc.agents.len());
            rc.agents.extend(reference_agents()?);
            rc.meta
                .insert("reference".into(), "against the methods".into());
            let dir = unit_dir(root, unit).expect("a references unit has a directory");
            let o = run_and_summarise(unit, &rc, &dir, registry, progress)?;
            say_if_resumed(unit, &[o]);
        }
        Unit::Single {
            method,
            replicate,
            stage,
        } => {
            let agent = checkpoint_agent(root, *method, *replicate, *stage);
            let seed = seeds::single(cfg.master_seed, *replicate);
            let mut rc = RunConfig::eval(agent, cfg.single_races, seed);
            rc.max_steps = cfg.max_steps;
            rc.meta = meta(cfg, *replicate, *stage);
            let dir = unit_dir(root, unit).expect("a single-agent unit has a directory");
            let o = run_and_summarise(unit, &rc, &dir, registry, progress)?;
            say_if_resumed(unit, &[o]);
        }
        Unit::References { replicate } => {
            // The same tracks as the seed's tournaments and single-agent runs, so the levels are
            // what a scripted driver scores on exactly those tracks.
            let dir = unit_dir(root, unit).expect("a references unit has a directory");
            let mut meta = reference_meta(cfg, *replicate, "round robin");
            let seed = seeds::tournament(cfg.master_seed, *replicate);
            let mut rc = RunConfig::tournament(reference_agents()?, cfg.races_per_pairing, seed);
            rc.max_steps = cfg.max_steps;
            rc.meta = meta.clone();
            let mut outcomes = vec![run_and_summarise(
                unit,
                &rc,
                &dir.join("round-robin"),
                registry,
                progress,
            )?];
            meta.insert("reference".into(), "alone".into());
            for agent in reference_agents()? {
                let seed = seeds::single(cfg.master_seed, *replicate);
                let d = dir.join(&agent.label);
                let mut rc = RunConfig::eval(agent, cfg.single_races, seed);
                rc.max_steps = cfg.max_steps;
                rc.meta = meta.clone();
                outcomes.push(run_and_summarise(unit, &rc, &d, registry, progress)?);
            }
            say_if_resumed(unit, &outcomes);
        }
        Unit::Report => {
            let _lock = foundation::files::DirLock::acquire(root)?;
            // A report killed mid-write left its temp files at the root.
            foundation::files::remove_temp_files(root)?;
            let outcome = report::rebuild(root)?;
            eprintln!(
                "report: {} run(s) summarised, {} file(s) written",
                outcome.runs.len(),
                outcome.files.len()
            );
            for m in &outcome.missing {
                eprintln!("report: missing unit {m}");
            }
            let pending = not_started(root, cfg);
            if !pending.is_empty() {
                eprintln!(
                    "report: {} of the plan's units have not run yet, so the figures cover part of the experiment (listed in missing.txt): {}",
                    pending.len(),
                    pending.join(" ")
                );
                let mut lines = outcome.missing.clone();
                lines.extend(pending.iter().map(|u| format!("{u}: not run yet")));
                foundation::files::write_atomic(
                    &root.join("missing.txt"),
                    (lines.join("\n") + "\n").as_bytes(),
                )?;
            }
        }
    }
    Ok(())
}

/// `REFERENCES` as agents.
fn reference_agents() -> Result<Vec<LabeledSpec>> {
    REFERENCES
        .iter()
        .map(|r| LabeledSpec::parse(r).map_err(anyhow::Error::from))
        .collect()
}

/// Runs (or resumes) one run directory of a unit, tournament or evaluation, and writes its
/// summaries.
fn run_and_summarise(
    unit: &Unit,
    rc: &RunConfig,
    dir: &Path,
    registry: &Registry,
    progress: bool,
) -> Result<arena::run_dir::RunOutcome> {
    let run = match rc.kind {
        arena::run_dir::RunKind::Tournament => tournament::run,
        arena::run_dir::RunKind::Eval => eval::run,
    };
    run(rc, dir, registry, progress)
        .and_then(|o| report::rebuild_run(dir).map(|_| o))
        .with_context(|| format!("unit {}", unit.id()))
}

/// Says so when an evaluation unit found races already done, so a resumed unit does not look like
/// a fresh run (a training unit says it itself).
fn say_if_resumed(unit: &Unit, outcomes: &[arena::run_dir::RunOutcome]) {
    let total: usize = outcomes.iter().map(|o| o.races_total).sum();
    let run: usize = outcomes.iter().map(|o| o.races_run).sum();
    if run == 0 {
        eprintln!("{}: already done ({total} races)", unit.id());
    } else if run < total {
        eprintln!(
            "{}: resumed: {} of {total} races were done, {run} run now",
            unit.id(),
            total - run
        );
    }
}
