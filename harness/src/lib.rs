//! mcr-bench's harness: everything the `harness` binary does, as a library so tests can call it.
//! Each subcommand lives in `commands/<name>.rs` with its clap `Args` and a `run` function.

pub mod commands;
// Races, tournaments, evaluations, statistics, figures, the experiment and comparisons.
pub mod compare;
pub mod eval;
pub mod figures;
pub mod interrupt;
pub mod leaderboard;
pub mod page;
pub mod progress;
pub mod race;
pub mod replay;
pub mod report;
pub mod report_page;
pub mod reproduce;
pub mod run_dir;
pub mod score_stats;
pub mod stats;
pub mod table;
pub mod tournament;
