//! mcr-bench's harness: everything the `harness` binary does, as a library so tests can call it.
//! Each subcommand lives in `commands/<name>.rs` with its clap `Args` and a `run` function.

pub mod commands;
// The experiment and comparisons, statistics, figures and pages.
pub mod compare;
pub mod figures;
pub mod gif;
pub mod leaderboard;
pub mod page;
pub mod report;
pub mod report_page;
pub mod reproduce;
pub mod score_stats;
pub mod stats;
pub mod table;

// The race engine, under its old paths (`harness::race`, `harness::run_dir`, …).
pub use arena::{eval, interrupt, progress, race, replay, run_dir, tournament};
