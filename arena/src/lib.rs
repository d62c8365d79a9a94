//! The race engine under the harness and the Python package (ARCHITECTURE.md, `arena/`): one race
//! between agents, the run directories that tournaments and single-agent evaluations resume
//! from, replays, and the request to stop.

pub mod eval;
pub mod interrupt;
pub mod progress;
pub mod race;
pub mod replay;
pub mod run_dir;
pub mod tournament;
