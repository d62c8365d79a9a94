//! The package's exceptions, the mapping of the env's errors onto them, and the panic guard every
//! entry point runs in: a Rust panic becomes `RustPanicError`, never an abort or a `BaseException`.

use env::EnvError;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};

create_exception!(
    mcr_bench,
    InvalidActionError,
    PyValueError,
    "An action the env cannot take: wrong shape or dtype, a NaN or infinity, an unknown or missing agent. The env is unchanged."
);
create_exception!(
    mcr_bench,
    EpisodeOverError,
    PyRuntimeError,
    "step() before reset() or after the episode ended; call reset(). The env is unchanged."
);
create_exception!(
    mcr_bench,
    AgentSpecError,
    PyValueError,
    "A bad agent spec string (unknown kind, bad parameter) or a checkpoint that cannot be loaded."
);
create_exception!(
    mcr_bench,
    RustPanicError,
    PyRuntimeError,
    "An internal error (a Rust panic) inside mcr_bench. The object that raised it must be reset before it is used again."
);

/// The env's typed errors as Python exceptions (the messages already say what is valid).
pub fn env_err(e: EnvError) -> PyErr {
    let msg = e.to_string();
    match e {
        EnvError::WrongActionCount { .. }
        | EnvError::NonFiniteAction { .. }
        | EnvError::ActionOutOfRange { .. } => InvalidActionError::new_err(msg),
        EnvError::NotReset | EnvError::EpisodeOver(_) => EpisodeOverError::new_err(msg),
        EnvError::ZeroAgents | EnvError::TooManyAgents { .. } | EnvError::InvalidConfig(_) => {
            PyValueError::new_err(msg)
        }
    }
}

/// A race's or a comparison's error: an action the env refused is the `InvalidActionError` the env
/// raises (the message names the agent's label, car, track and step), anything else a
/// `RuntimeError`.
pub fn race_err(e: anyhow::Error) -> PyErr {
    match e.chain().find_map(|c| c.downcast_ref::<EnvError>()) {
        Some(EnvError::ActionOutOfRange { .. } | EnvError::NonFiniteAction { .. }) => {
            InvalidActionError::new_err(format!("{e:#}"))
        }
        _ => PyRuntimeError::new_err(format!("{e:#}")),
    }
}

/// Runs `f`, turning a panic into `RustPanicError` (with the panic's message).
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic payload".into());
            Err(RustPanicError::new_err(format!(
                "internal error in mcr_bench (a Rust panic: {what}); the object is unusable until reset"
            )))
        }
    }
}
