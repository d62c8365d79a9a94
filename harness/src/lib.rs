//! mcr-bench's harness: everything the `harness` binary does, as a library so tests can call it.
//! Each subcommand lives in `commands/<name>.rs` with its clap `Args` and a `run` function.

pub mod commands;

// The experiments and their reports, under their old paths (`harness::compare`, `harness::report`, …).
pub use experiments::{
    compare, figures, gif, leaderboard, page, report, report_page, reproduce, score_stats, stats,
    table,
};
// The race engine, under its old paths (`harness::race`, `harness::run_dir`, …).
pub use arena::{eval, interrupt, progress, race, replay, run_dir, tournament};
