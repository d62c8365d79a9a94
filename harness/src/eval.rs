//! Single-agent evaluation (protocol.md, "Units of work": single): the agent alone on the track
//! (num_agents = 1), one race per track, tracks [`crate::race::track_seed`]`(seed, r)` — the same
//! tracks a tournament with that seed uses, so driving skill and competing are measured on one set.
//! Writes `scores.csv` (one row per race) and, via `report`, `eval_summary.csv`.

use crate::tournament::{self, AgentEntry, RunConfig, RunKind, RunOutcome};
use anyhow::{Result, ensure};
use baselines::Registry;
use std::path::Path;

/// An eval config for one agent spec (labelled by its spec string).
pub fn config(agent: &str, races: usize, seed: u64) -> Result<RunConfig> {
    let spec = baselines::AgentSpec::parse(agent).map_err(anyhow::Error::from)?;
    Ok(RunConfig::eval(AgentEntry { label: spec.to_string(), spec: spec.to_string() }, races, seed))
}

/// Runs (or resumes) the evaluation and rebuilds its summary.
pub fn run(cfg: &RunConfig, dir: &Path, registry: &Registry, progress: bool) -> Result<RunOutcome> {
    ensure!(cfg.kind == RunKind::Eval, "eval::run needs an eval config");
    let out = tournament::execute(cfg, dir, registry, progress)?;
    crate::report::rebuild_run(dir)?;
    Ok(out)
}
