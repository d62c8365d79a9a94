//! One module per subcommand: its clap `Args` and a `run` that parses and calls the library.
//! Env tools: track, trace, bench_env, render.

use anyhow::{Context, Result};

pub mod bench_env;
pub mod render;
pub mod trace;
pub mod track;
// Races and their evaluation: race, tournament, eval, stats, report.
pub mod eval;
pub mod race;
pub mod report;
pub mod stats;
pub mod tournament;
// The dlc crate's methods: train, imagine, bench-train; and the whole experiment.
pub mod bench_train;
pub mod imagine;
pub mod reproduce;
pub mod train;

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
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .context("thread pool")?
            .install(f)),
    }
}
