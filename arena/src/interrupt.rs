//! A request to stop, made from outside the harness (the Python package on Ctrl-C): a race checks
//! it before each step and a run before each race, and they end with [`Interrupted`]. Races that
//! finished are already in the run's CSV, so rerunning resumes (docs/protocol.md#running-it). The
//! command line never sets it: there Ctrl-C ends the process, which resumes the same way.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The error a race or run ends with when a stop was requested.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interrupted;

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted: finished races are kept, rerun to resume")
    }
}

impl std::error::Error for Interrupted {}

/// Asks every race and run of this process to stop at its next check.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Withdraws the request (before new work starts).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// `Err(Interrupted)` if a stop was requested.
pub fn check() -> anyhow::Result<()> {
    if REQUESTED.load(Ordering::Relaxed) {
        Err(Interrupted.into())
    } else {
        Ok(())
    }
}
