//! `mcr_bench._core`: the Rust half of the `mcr_bench` Python package (python/mcr_bench/ is the
//! other half: the PettingZoo, Gymnasium and vector envs, argument checks, numpy arrays).
//!
//! Every entry point runs inside [`errors::guard`], so a Rust panic reaches Python as
//! `RustPanicError` (a `RuntimeError`); env errors become `InvalidActionError` (a `ValueError`),
//! `EpisodeOverError` (a `RuntimeError`) or `ValueError`. Env steps run with the GIL released.

mod agents;
mod compare;
mod convert;
mod core_env;
mod errors;
mod signals;
mod vector;

use pyo3::prelude::*;

/// Step `k`'s actions in `harness bench-env`'s pattern (commands/bench_env.rs): cars steer a
/// sine in alternating directions at 0.6 gas.
fn bench_actions(k: u64, agents: usize) -> Vec<env::Action> {
    let steer = (k as f64 / 25.0).sin() * 0.6;
    (0..agents)
        .map(|i| env::Action::new(if i % 2 == 0 { steer } else { -steer }, 0.6, 0.0))
        .collect()
}

/// The reset seed `VectorEnv.reset(seed=master)` gives env `i`: `arena::race::track_seed(master,
/// i)`, the seed of track i of master seed `master` in the harness.
#[pyfunction]
fn env_seed(master: u64, i: u64) -> u64 {
    vector::env_seed(master, i)
}

/// The agent seed of car `car` in race `race` of pairing `pairing` (`harness race --seed S` uses
/// `agent_seed(S, 0, 0, car)`).
#[pyfunction]
fn agent_seed(master: u64, pairing: u64, race: u64, car: u64) -> u64 {
    arena::race::agent_seed(master, pairing, race, car)
}

/// `harness bench-env`'s loop in this process, for `python/bench.py`: `steps` env steps of
/// `agents` cars (both views rendered) with its action pattern, starting from `reset(Some(0))`,
/// continuing from step `offset` of the pattern; returns the seconds they took. Comparing it with
/// the same steps through `parallel_env` in the same process isolates the Python layer's cost.
#[pyfunction]
fn _bench_rust_steps(py: Python<'_>, agents: usize, steps: u64, offset: u64) -> PyResult<f64> {
    errors::guard(|| {
        let mut e = env::MultiCarRacing::new(env::EnvConfig {
            num_agents: agents,
            ..env::EnvConfig::default()
        })
        .map_err(errors::env_err)?;
        e.reset(Some(0)).map_err(errors::env_err)?;
        py.detach(|| {
            let t0 = std::time::Instant::now();
            for k in offset..offset + steps {
                let actions = bench_actions(k, agents);
                let r = e.step(&actions).map_err(errors::env_err)?;
                if r.terminated[0] || r.truncated[0] {
                    e.reset(None).map_err(errors::env_err)?;
                }
            }
            Ok(t0.elapsed().as_secs_f64())
        })
    })
}

/// The same loop over `num_envs` envs of `agents` cars on this thread (env i reset with
/// `env_seed(0, i)`, each stepped with the pattern at step k, reset on its end): what
/// `VectorEnv(num_envs, threads=1)` does without Python, for `python/bench.py`. Returns seconds.
#[pyfunction]
fn _bench_rust_vec_steps(
    py: Python<'_>,
    num_envs: usize,
    agents: usize,
    steps: u64,
    offset: u64,
) -> PyResult<f64> {
    errors::guard(|| {
        let config = env::EnvConfig {
            num_agents: agents,
            ..env::EnvConfig::default()
        };
        let mut v = env::VecEnv::new(config, num_envs).map_err(errors::env_err)?;
        for (i, e) in v.envs.iter_mut().enumerate() {
            e.reset(Some(vector::env_seed(0, i as u64)))
                .map_err(errors::env_err)?;
        }
        py.detach(|| {
            let t0 = std::time::Instant::now();
            for k in offset..offset + steps {
                let actions = bench_actions(k, agents);
                for e in v.envs.iter_mut() {
                    let r = e.step(&actions).map_err(errors::env_err)?;
                    if r.terminated[0] || r.truncated[0] {
                        e.reset(None).map_err(errors::env_err)?;
                    }
                }
            }
            Ok(t0.elapsed().as_secs_f64())
        })
    })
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
    m.add_function(wrap_pyfunction!(compare::compare_json, m)?)?;
    m.add_function(wrap_pyfunction!(env_seed, m)?)?;
    m.add_function(wrap_pyfunction!(agent_seed, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(vector::_fits_in_memory, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_rust_steps, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_rust_vec_steps, m)?)?;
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
