//! Single-agent evaluation (docs/protocol.md#single-agent-evaluations): the agent alone on the
//! track (num_agents = 1), one race per track, tracks [`crate::race::track_seed`]`(seed, r)` — the
//! tracks a tournament with the same seed races, so both can be measured on one set.
//! Writes `scores.csv` (one row per race) in a run directory; `report` adds `eval_summary.csv`.

use crate::run_dir::{Job, RunConfig, RunKind, RunOutcome};
use anyhow::{Result, ensure};
use baselines::Registry;
use std::path::Path;

/// An eval config for one agent, `SPEC` or `LABEL@SPEC`.
pub fn config(agent: &str, races: usize, seed: u64) -> Result<RunConfig> {
    let mut e = baselines::parse_labeled_list(agent)?;
    ensure!(
        e.len() == 1,
        "--agent takes one agent, got {}: {agent:?}",
        e.len()
    );
    Ok(RunConfig::eval(e.remove(0), races, seed))
}

/// The races of an eval config, in race order: race r alone on track r.
pub fn jobs(cfg: &RunConfig) -> Vec<Job> {
    (0..cfg.races)
        .map(|r| Job {
            race: r,
            pairing: 0,
            race_in_pairing: r,
            track: r,
            swapped: false,
            cars: vec![0],
            setup: cfg.race_setup(r, 0, r, 1),
        })
        .collect()
}

/// Runs (or resumes) the evaluation into `dir` (its summary: `report::rebuild_run`).
pub fn run(cfg: &RunConfig, dir: &Path, registry: &Registry, progress: bool) -> Result<RunOutcome> {
    ensure!(cfg.kind == RunKind::Eval, "eval::run needs an eval config");
    crate::run_dir::execute(cfg, jobs, dir, registry, progress)
}
