//! `mcr_bench._core`: the Rust half of the `mcr_bench` Python package (python/mcr_bench/ is the
//! other half: the PettingZoo, Gymnasium and vector envs, argument checks, numpy arrays).
//!
//! Every entry point runs inside [`errors::guard`], so a Rust panic reaches Python as
//! `RustPanicError` (a `RuntimeError`); env errors become `InvalidActionError` (a `ValueError`),
//! `EpisodeOverError` (a `RuntimeError`) or `ValueError`. Env steps run with the GIL released.

mod agents;
mod convert;
mod core_env;
mod errors;
mod vector;

use pyo3::prelude::*;

/// The reset seed `VectorEnv.reset(seed=master)` gives env `i`: `harness::race::track_seed(master,
/// i)`, the seed of track i of master seed `master` in the harness.
#[pyfunction]
fn env_seed(master: u64, i: u64) -> u64 {
    vector::env_seed(master, i)
}

/// The agent seed of car `car` in race `race` of pairing `pairing` (`harness race --seed S` uses
/// `agent_seed(S, 0, 0, car)`).
#[pyfunction]
fn agent_seed(master: u64, pairing: u64, race: u64, car: u64) -> u64 {
    harness::race::agent_seed(master, pairing, race, car)
}

/// Panics inside the guard (tests check that a panic becomes `RustPanicError`).
#[pyfunction]
fn _panic_for_tests() -> PyResult<()> {
    errors::guard(|| panic!("deliberate panic for the tests"))
}

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<core_env::CoreEnv>()?;
    m.add_class::<vector::CoreVectorEnv>()?;
    m.add_class::<agents::CoreAgent>()?;
    m.add_function(wrap_pyfunction!(agents::race_json, m)?)?;
    m.add_function(wrap_pyfunction!(env_seed, m)?)?;
    m.add_function(wrap_pyfunction!(agent_seed, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add(
        "InvalidActionError",
        py.get_type::<errors::InvalidActionError>(),
    )?;
    m.add(
        "EpisodeOverError",
        py.get_type::<errors::EpisodeOverError>(),
    )?;
    m.add("AgentSpecError", py.get_type::<errors::AgentSpecError>())?;
    m.add("RustPanicError", py.get_type::<errors::RustPanicError>())?;
    m.add("OBS_LEN", env::OBS_LEN)?;
    Ok(())
}
