//! The run-directory engine that tournaments and single-agent evaluations share
//! (docs/protocol.md#units-of-work).
//!
//! `DIR/run.json` holds the full [`RunConfig`]. Starting a run in a directory that holds another
//! config is an error and nothing is touched; the same config resumes. Races are appended to the
//! raw CSV as they finish, all rows of a race in one write, so an interrupted run leaves complete
//! races plus at most one torn tail, which the resume drops (a race with missing rows is re-run).
//! When all races are in, the raw CSV is rewritten sorted by race (atomically), so its bytes do
//! not depend on thread count or completion order. The schedule (which races, on which tracks,
//! which agent in which car) is the caller's: `tournament::jobs`, `eval::jobs`.

mod config;
mod execute;
mod manifest;
mod raw_csv;

pub use config::{Job, RunConfig, RunKind};
pub use execute::{RunOutcome, execute};
pub use manifest::{MANIFEST, RUN_FORMAT, open_run_dir, read_config};
pub use raw_csv::{
    Outcome, RACES_CSV, RaceRow, RawRow, SCORES_CSV, ScoreRow, file_name, header, race_bytes,
    race_rows, read_complete, read_complete_rows, read_rows, score_rows, shortest,
};
