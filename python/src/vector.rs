//! `CoreVectorEnv`: the env crate's `VecEnv` stepped on rayon threads with the GIL released, with
//! Gymnasium's next-step auto-reset. Observations are written by the worker threads straight into
//! the `bytearray` that numpy then wraps.
//!
//! Seeds: `reset(seed=S)` resets env i with `env_seed(S, i) = harness::race::track_seed(S, i)`
//! (`mix(&[TAG_TRACK, S, i]) >> 33`, baselines::seed), the track seed the harness gives track i
//! of master seed S. Each env is deterministic and independent, so results do not depend on
//! the thread count.

use crate::convert::{actions_from_bytes, bytearray_filled, parse_direction, parse_start_order};
use crate::errors::{RustPanicError, env_err, guard};
use env::{Action, EnvConfig, OBS_LEN, VecEnv};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};
use rayon::prelude::*;

/// The reset seed of env `i` under master seed `master`.
pub fn env_seed(master: u64, i: u64) -> u64 {
    harness::race::track_seed(master, i)
}

/// What `step` returns: (observations, rewards as f32 bytes, terminated, truncated, infos).
type StepOut<'py> = (
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
    Vec<bool>,
    Vec<bool>,
    Bound<'py, PyDict>,
);

#[pyclass(module = "mcr_bench._core")]
pub struct CoreVectorEnv {
    vec: VecEnv,
    pool: Option<rayon::ThreadPool>,
    /// Env i ended at the last step: the next step resets it instead of stepping it.
    needs_reset: Vec<bool>,
    started: bool,
    /// Set by a panic; cleared by `reset`.
    poisoned: bool,
}

/// One env's outcome of a vector step.
#[derive(Clone, Default)]
struct Out {
    rewards: Vec<f64>,
    terminated: bool,
    truncated: bool,
    reset: bool,
    step: u32,
    tiles: Vec<usize>,
    returns: Vec<f64>,
    error: Option<String>,
}

impl CoreVectorEnv {
    fn run<T: Send>(&self, f: impl FnOnce() -> T + Send) -> T {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    fn infos<'py>(&self, py: Python<'py>, outs: &[Out]) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let steps: Vec<u32> = outs.iter().map(|o| o.step).collect();
        let tiles: Vec<usize> = outs.iter().flat_map(|o| o.tiles.clone()).collect();
        let returns: Vec<f64> = outs.iter().flat_map(|o| o.returns.clone()).collect();
        let reset: Vec<bool> = outs.iter().map(|o| o.reset).collect();
        d.set_item("step", steps)?;
        d.set_item("tiles_visited", tiles)?;
        d.set_item("returns", returns)?;
        d.set_item("reset", reset)?;
        Ok(d)
    }
}

fn summarize(env: &env::MultiCarRacing, reset: bool) -> Out {
    let s = env.state();
    Out {
        rewards: vec![0.0; s.cars.len()],
        reset,
        step: s.step,
        tiles: s.cars.iter().map(|c| c.tiles_visited).collect(),
        returns: s.cars.iter().map(|c| c.returns).collect(),
        ..Out::default()
    }
}

#[pymethods]
impl CoreVectorEnv {
    #[new]
    #[pyo3(signature = (num_envs, num_agents = 2, max_steps = 1000, threads = None, direction = None, start_order = None))]
    fn new(
        num_envs: usize,
        num_agents: usize,
        max_steps: u32,
        threads: Option<usize>,
        direction: Option<&str>,
        start_order: Option<&str>,
    ) -> PyResult<Self> {
        guard(|| {
            if num_envs == 0 {
                return Err(PyValueError::new_err("num_envs must be at least 1"));
            }
            let (use_random_direction, direction) = parse_direction(direction)?;
            let config = EnvConfig {
                num_agents,
                max_episode_steps: max_steps,
                use_random_direction,
                direction,
                start_order: parse_start_order(start_order)?,
                ..EnvConfig::default()
            };
            let pool = match threads {
                None => None,
                Some(0) => {
                    return Err(PyValueError::new_err(
                        "threads must be at least 1, or None for one per core",
                    ));
                }
                Some(k) => Some(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(k)
                        .build()
                        .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?,
                ),
            };
            Ok(CoreVectorEnv {
                vec: VecEnv::new(config, num_envs).map_err(env_err)?,
                pool,
                needs_reset: vec![false; num_envs],
                started: false,
                poisoned: false,
            })
        })
    }

    /// Resets every env: with `seeds` (one per env) if given, else with `env_seed(seed, i)`, else
    /// (seed None) continuing each env's streams (the first reset uses master seed 0).
    #[pyo3(signature = (seed = None, seeds = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<(Bound<'py, PyByteArray>, Bound<'py, PyDict>)> {
        let n = self.vec.envs.len();
        let a = self.vec.envs[0].num_agents();
        let per_env: Vec<Option<u64>> = match (seeds, seed) {
            (Some(s), _) => {
                if s.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "seed is a list of {} seeds; give one per env ({n}) or one int",
                        s.len()
                    )));
                }
                s.into_iter().map(Some).collect()
            }
            (None, Some(m)) => (0..n as u64).map(|i| Some(env_seed(m, i))).collect(),
            (None, None) if !self.started => (0..n as u64).map(|i| Some(env_seed(0, i))).collect(),
            (None, None) => vec![None; n],
        };
        let out = guard(|| {
            let pool = &self.pool;
            let vec = &mut self.vec;
            let results = py.detach(|| match pool {
                Some(p) => p.install(|| vec.reset(&per_env)),
                None => vec.reset(&per_env),
            });
            let obs = PyByteArray::new_with(py, n * a * OBS_LEN, |buf| {
                for (chunk, r) in buf.chunks_exact_mut(a * OBS_LEN).zip(&results) {
                    let o = r.as_ref().map_err(|e| env_err(e.clone()))?;
                    for (c, v) in chunk.chunks_exact_mut(OBS_LEN).zip(o) {
                        c.copy_from_slice(v);
                    }
                }
                Ok(())
            })?;
            let outs: Vec<Out> = self.vec.envs.iter().map(|e| summarize(e, true)).collect();
            Ok((obs, self.infos(py, &outs)?))
        });
        match &out {
            Ok(_) => {
                self.needs_reset.fill(false);
                self.started = true;
                self.poisoned = false;
            }
            Err(e) if e.is_instance_of::<RustPanicError>(py) => self.poisoned = true,
            Err(_) => {}
        }
        out
    }

    /// One step of every env from `actions` (little-endian f64 bytes, num_envs × num_agents × 3)
    /// → (observations, rewards f32 bytes, terminated, truncated, infos). An env that ended at the
    /// previous step is reset instead (its actions are ignored; reward 0, not terminated).
    fn step<'py>(&mut self, py: Python<'py>, actions: &[u8]) -> PyResult<StepOut<'py>> {
        if self.poisoned {
            return Err(RustPanicError::new_err(
                "an earlier internal error left this VectorEnv in an unknown state; call reset()",
            ));
        }
        if !self.started {
            return Err(crate::errors::EpisodeOverError::new_err(
                "step() called before reset(): call reset first",
            ));
        }
        let n = self.vec.envs.len();
        let a = self.vec.envs[0].num_agents();
        let flat = actions_from_bytes(actions, n * a)?;
        for (k, act) in flat.iter().enumerate() {
            for (field, v) in [("steer", act.steer), ("gas", act.gas), ("brake", act.brake)] {
                if !v.is_finite() {
                    return Err(crate::errors::InvalidActionError::new_err(format!(
                        "actions[{}, {}] has a non-finite {field} ({v}); actions must be finite numbers",
                        k / a,
                        k % a
                    )));
                }
            }
        }
        let per_env: Vec<&[Action]> = flat.chunks_exact(a).collect();
        let result = guard(|| {
            let mut outs = vec![Out::default(); n];
            // Every chunk is written, or its env reports an error and the array is dropped unseen.
            let obs = bytearray_filled(py, n * a * OBS_LEN, |buf| {
                let pool = &self.pool;
                let envs = &mut self.vec.envs;
                let needs = &mut self.needs_reset;
                let outs = &mut outs;
                let mut work = move || {
                    buf.par_chunks_mut(a * OBS_LEN)
                        .zip(envs.par_iter_mut())
                        .zip(needs.par_iter_mut())
                        .zip(per_env.par_iter())
                        .zip(outs.par_iter_mut())
                        .for_each(|((((chunk, env), needs_reset), acts), out)| {
                            let copy = |chunk: &mut [u8], obs: &[Vec<u8>]| {
                                for (c, v) in chunk.chunks_exact_mut(OBS_LEN).zip(obs) {
                                    c.copy_from_slice(v);
                                }
                            };
                            if *needs_reset {
                                match env.reset(None) {
                                    Ok(obs) => {
                                        copy(chunk, &obs);
                                        *out = summarize(env, true);
                                        *needs_reset = false;
                                    }
                                    Err(e) => out.error = Some(e.to_string()),
                                }
                                return;
                            }
                            match env.step(acts) {
                                Ok(r) => {
                                    copy(chunk, &r.observations);
                                    *needs_reset = r.terminated[0] || r.truncated[0];
                                    *out = Out {
                                        rewards: r.rewards,
                                        terminated: r.terminated[0],
                                        truncated: r.truncated[0],
                                        reset: false,
                                        step: r.info.step,
                                        tiles: r.info.tiles_visited,
                                        returns: r.info.returns,
                                        error: None,
                                    };
                                }
                                Err(e) => out.error = Some(e.to_string()),
                            }
                        });
                };
                py.detach(|| match pool {
                    Some(p) => p.install(work),
                    None => work(),
                });
            })?;
            if let Some((i, e)) = outs
                .iter()
                .enumerate()
                .find_map(|(i, o)| o.error.as_ref().map(|e| (i, e)))
            {
                return Err(RustPanicError::new_err(format!(
                    "env {i} failed after the actions were checked ({e}); call reset()"
                )));
            }
            let rewards: Vec<f32> = outs
                .iter()
                .flat_map(|o| o.rewards.iter().map(|&r| r as f32))
                .collect();
            let rew = PyByteArray::new_with(py, rewards.len() * 4, |b| {
                for (c, r) in b.chunks_exact_mut(4).zip(&rewards) {
                    c.copy_from_slice(&r.to_le_bytes());
                }
                Ok(())
            })?;
            let term = outs.iter().map(|o| o.terminated).collect();
            let trunc = outs.iter().map(|o| o.truncated).collect();
            Ok((obs, rew, term, trunc, self.infos(py, &outs)?))
        });
        if let Err(e) = &result
            && e.is_instance_of::<RustPanicError>(py)
        {
            self.poisoned = true;
        }
        result
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.vec.envs.len()
    }

    #[getter]
    fn num_agents(&self) -> usize {
        self.vec.envs[0].num_agents()
    }

    /// Threads the envs are stepped on (the global pool's size when `threads=None`).
    #[getter]
    fn threads(&self) -> usize {
        self.run(rayon::current_num_threads)
    }
}
