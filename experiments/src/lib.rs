//! The experiments of mcr-bench and what they report: `reproduce` (the paper's protocol as a plan
//! of resumable units), `compare` (your agents against the trained baselines), and the report that
//! rebuilds every summary, figure and results page from a run directory's raw CSVs. The `harness`
//! binary and the Python package's `compare()` both call them (ARCHITECTURE.md).

pub mod compare;
pub mod reproduce;
// What a run directory reports: summaries, statistics, figures and pages.
pub mod figures;
pub mod gif;
pub mod leaderboard;
pub mod page;
pub mod report;
pub mod report_page;
pub mod score_stats;
pub mod stats;
pub mod table;
