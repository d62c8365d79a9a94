//! Long calls that answer signals (Ctrl-C) while they run. The work runs on a scoped thread while
//! the calling thread waits with the GIL released, taking it back every [`POLL`] to run Python's
//! signal handlers (`Python::check_signals`): a user's handler runs within a poll, not when the
//! call ends. The first exception a handler raises (Ctrl-C's `KeyboardInterrupt`) is returned
//! beside the work's value and asks the harness to stop (`arena::interrupt`), so a race ends at
//! its next step and a run before its next race. Python runs handlers on its main thread only, so a
//! call from another thread is interrupted by nothing, as in Python itself.

use pyo3::prelude::*;
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// How often the waiting thread runs the signal handlers.
const POLL: Duration = Duration::from_millis(20);

/// Runs `work` to its end and returns its value with the first exception a signal handler raised
/// meanwhile, if any.
pub fn run<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> (T, Option<PyErr>) {
    arena::interrupt::clear();
    let done = (Mutex::new(false), Condvar::new());
    let (value, raised) = std::thread::scope(|s| {
        let handle = s.spawn(|| {
            let v = work();
            *done.0.lock().unwrap() = true;
            done.1.notify_all();
            v
        });
        let mut raised: Option<PyErr> = None;
        loop {
            let finished = py.detach(|| {
                let guard = done.0.lock().unwrap();
                let (guard, _) = done.1.wait_timeout_while(guard, POLL, |d| !*d).unwrap();
                *guard
            });
            // A work that panicked never sets `done`: its thread has ended all the same.
            if finished || handle.is_finished() {
                break;
            }
            if raised.is_none()
                && let Err(e) = py.check_signals()
            {
                arena::interrupt::request();
                raised = Some(e);
            }
        }
        match handle.join() {
            Ok(v) => (v, raised),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    });
    arena::interrupt::clear();
    (value, raised)
}

/// Runs a short `work` on the calling thread with the GIL released, then Python's signal
/// handlers: a signal that came meanwhile is returned beside the value, as [`run`] returns it,
/// without the helper thread a call of a millisecond or two does not need.
pub fn run_short<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> (T, Option<PyErr>) {
    let value = py.detach(work);
    (value, py.check_signals().err())
}
