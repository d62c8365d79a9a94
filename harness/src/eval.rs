//! Single-agent evaluation (docs/protocol.md#single-agent-evaluations): the agent alone on the
//! track (num_agents = 1), one race per track, tracks [`crate::race::track_seed`]`(seed, r)` — the
//! tracks a tournament with the same seed races, so both can be measured on one set.
//! Writes `scores.csv` (one row per race) and, via `report`, `eval_summary.csv`.

use crate::tournament::{self, AgentEntry, RunConfig, RunKind, RunOutcome};
use anyhow::{Result, ensure};
use baselines::Registry;
use std::path::Path;

/// An eval config for one agent, `SPEC` or `LABEL@SPEC` (see `tournament::entries_from_list`).
pub fn config(agent: &str, races: usize, seed: u64) -> Result<RunConfig> {
    let mut e: Vec<AgentEntry> = tournament::entries_from_list(agent)?;
    ensure!(
        e.len() == 1,
        "--agent takes one agent, got {}: {agent:?}",
        e.len()
    );
    Ok(RunConfig::eval(e.remove(0), races, seed))
}

/// Runs (or resumes) the evaluation and rebuilds its summary.
pub fn run(cfg: &RunConfig, dir: &Path, registry: &Registry, progress: bool) -> Result<RunOutcome> {
    ensure!(cfg.kind == RunKind::Eval, "eval::run needs an eval config");
    let out = tournament::execute(cfg, dir, registry, progress)?;
    crate::report::rebuild_run(dir)?;
    Ok(out)
}
