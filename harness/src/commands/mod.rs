//! One module per subcommand: its clap `Args` and a `run` that parses and calls the library.
//! Env tools: track, trace, bench_env, render; bench_gemm, the machine's GEMM peak.

use anyhow::{Context, Result};
use arena::race::DirectionChoice;
use arena::run_dir::RunConfig;

pub mod bench_env;
pub mod bench_gemm;
pub mod render;
pub mod trace;
pub mod track;
// Races and their evaluation: race, replay, tournament, eval, stats, report, compare.
pub mod compare;
pub mod eval;
pub mod race;
pub mod replay;
pub mod report;
pub mod stats;
pub mod tournament;
// The dlc crate's methods: train, imagine, bench-train, step-case, export; and the whole experiment.
pub mod bench_train;
pub mod export;
pub mod imagine;
pub mod reproduce;
pub mod step_case;
pub mod train;

/// The race settings `tournament` and `eval` share.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Driving direction: ccw, cw, or random (drawn by the env from each track's seed, the
    /// original's default).
    #[arg(long, value_enum, default_value_t = DirectionChoice::Random)]
    pub direction: DirectionChoice,
    /// Env steps per race (gym's TimeLimit; the original's is 1000).
    #[arg(long, default_value_t = 1000)]
    pub max_steps: u32,
    /// Labels recorded in run.json and used by reports, `key=value` (repeatable), e.g. stage=50.
    #[arg(long = "meta", value_parser = parse_meta)]
    pub meta: Vec<(String, String)>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

impl RunArgs {
    /// Sets the run's direction, race length and labels.
    pub fn apply(&self, cfg: &mut RunConfig) {
        cfg.direction = self.direction;
        cfg.max_steps = self.max_steps;
        cfg.meta = self.meta.iter().cloned().collect();
    }
}

/// `--meta key=value`.
pub fn parse_meta(s: &str) -> Result<(String, String), String> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| format!("--meta takes key=value, got {s:?}"))
}

/// Runs `f` on a pool of `threads` threads (default: the global pool).
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(f()),
        Some(0) => anyhow::bail!("--threads must be at least 1 (or left out: one per core)"),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("thread pool")?
            .install(f)),
    }
}
