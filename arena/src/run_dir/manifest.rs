//! `run.json`: a run directory's identity. A directory holding another config is refused untouched;
//! the same config resumes. The identity is the content, never the path a run was reached by: a
//! reproduce unit's checkpoints are compared by their place in the experiment (`train/dlc-s0@60`),
//! so a moved, copied or differently spelled `--out` resumes (docs/protocol.md#run-directories).

use super::RunConfig;
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The manifest's format version.
pub const RUN_FORMAT: u32 = 1;
pub const MANIFEST: &str = "run.json";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    config: RunConfig,
}

/// Prepares `dir` for `cfg`: creates it, or checks that it holds the same config (resume), and
/// removes the temp files an interrupted run left. Call it holding the directory's lock.
pub fn open_run_dir(dir: &Path, cfg: &RunConfig) -> Result<()> {
    foundation::files::ensure_ours(dir, MANIFEST, "run", &[])?;
    foundation::files::remove_temp_files(dir)?;
    let manifest_path = dir.join(MANIFEST);
    let want = Manifest {
        format: RUN_FORMAT,
        config: cfg.clone(),
    };
    let found: Option<Manifest> =
        foundation::files::read_manifest(&manifest_path, "run manifest of this harness")?;
    if let Some(have) = found {
        if identity(&have.config) != identity(&want.config) || have.format != want.format {
            let json = |m: &Manifest| serde_json::to_value(m).expect("a manifest serialises");
            bail!(
                "{} holds a different run; refusing to touch it (use another --out, or delete it). It differs in {} (directory → now)",
                dir.display(),
                foundation::files::describe_changes(&json(&have), &json(&want))
            );
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    foundation::files::write_manifest(&manifest_path, &want)
}

/// What makes two configs the same run. In a reproduce unit (`meta.preset` set) every
/// `checkpoint:ROOT/train/NAME@N` is one of the experiment's own trainings, so ROOT, the `--out` as
/// it was typed then, is dropped: `checkpoint:train/NAME@N`.
fn identity(cfg: &RunConfig) -> RunConfig {
    let mut cfg = cfg.clone();
    if !cfg.meta.contains_key("preset") {
        return cfg;
    }
    for a in &mut cfg.agents {
        if a.spec.name != "checkpoint" {
            continue;
        }
        let Some(arg) = a.spec.arg.as_mut() else {
            continue;
        };
        let parts: Vec<&str> = arg.split('/').filter(|p| !p.is_empty()).collect();
        if parts.len() >= 2 && parts[parts.len() - 2] == "train" {
            *arg = format!("train/{}", parts[parts.len() - 1]);
        }
    }
    cfg
}

/// Reads a run directory's config.
pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let p = dir.join(MANIFEST);
    let m: Manifest = foundation::files::read_manifest(&p, "run manifest of this harness")?
        .ok_or_else(|| {
            anyhow::anyhow!("{} is not a run directory (no {MANIFEST})", dir.display())
        })?;
    ensure!(
        m.format == RUN_FORMAT,
        "{} has format {}, this harness reads {RUN_FORMAT}",
        p.display(),
        m.format
    );
    Ok(m.config)
}

#[cfg(test)]
mod tests {
    use super::*;
    use baselines::LabeledSpec;

    fn with_agent(spec: &str, preset: bool) -> RunConfig {
        let mut c = RunConfig::tournament(vec![LabeledSpec::parse(spec).unwrap()], 2, 7);
        if preset {
            c.meta.insert("preset".into(), "smoke".into());
        }
        c
    }

    #[test]
    fn a_reproduce_unit_is_the_same_run_wherever_its_root_is() {
        let a = with_agent("dlc@checkpoint:results/runs/x/train/dlc-s0@2", true);
        let b = with_agent("dlc@checkpoint:/tmp/elsewhere/./train/dlc-s0@2", true);
        assert_eq!(identity(&a), identity(&b));
        // Another training or stage of the experiment is another run.
        let c = with_agent("dlc@checkpoint:results/runs/x/train/dlc-s1@2", true);
        let d = with_agent("dlc@checkpoint:results/runs/x/train/dlc-s0@1", true);
        assert_ne!(identity(&a), identity(&c));
        assert_ne!(identity(&a), identity(&d));
    }

    #[test]
    fn outside_reproduce_a_checkpoint_path_is_part_of_the_run() {
        let a = with_agent("dlc@checkpoint:/a/train/dlc-s0@2", false);
        let b = with_agent("dlc@checkpoint:/b/train/dlc-s0@2", false);
        assert_ne!(identity(&a), identity(&b));
    }
}
