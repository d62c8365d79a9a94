//! `CoreVectorEnv`: the env crate's `VecEnv` stepped on rayon threads with the GIL released, with
//! Gymnasium's next-step auto-reset. Observations are written by the worker threads straight into
//! the `bytearray` that numpy then wraps.
//!
//! Seeds: `reset(seed=S)` resets env i with `env_seed(S, i) = arena::race::track_seed(S, i)`
//! (the seed plan's `foundation::seeds::track`), the track seed the harness gives track i
//! of master seed S. Each env is deterministic and independent, so results do not depend on
//! the thread count.

use crate::convert::{actions_from_bytes, bytearray_filled, env_config};
use crate::errors::{RustPanicError, env_err, guard};
use env::{Action, OBS_LEN, VecEnv};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};
use rayon::prelude::*;

/// The reset seed of env `i` under master seed `master`.
pub fn env_seed(master: u64, i: u64) -> u64 {
    arena::race::track_seed(master, i)
}

/// What `step` returns, as bytes for numpy: (observations, rewards f32, terminated u8,
/// truncated u8, infos, and the exception a signal handler raised during the step, if one did).
type StepOut<'py> = (
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
    Bound<'py, PyDict>,
    Option<Py<PyAny>>,
);

/// From this many envs a step runs beside a thread that runs the signal handlers while it works
/// (`signals::run`); fewer finish before a poll would come.
const SIGNALS_DURING_STEP: usize = 16;

#[pyclass(module = "mcr_bench._core")]
pub struct CoreVectorEnv {
    vec: VecEnv,
    threads: Threads,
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

/// Where the envs step: the calling thread itself (`threads=1`: no hand-over to a pool thread,
/// which cost a thread wake-up per step), a pool of its own (`threads=k`), or rayon's global pool
/// (`threads=None`).
enum Threads {
    Caller,
    Pool(rayon::ThreadPool),
    Global,
}

/// `values` as a bytearray of their little-endian bytes.
fn le_bytes<'py, T: Copy, const N: usize>(
    py: Python<'py>,
    values: &[T],
    to: fn(T) -> [u8; N],
) -> PyResult<Bound<'py, PyByteArray>> {
    bytearray_filled(py, values.len() * N, |b| {
        for (c, v) in b.chunks_exact_mut(N).zip(values) {
            c.copy_from_slice(&to(*v));
        }
    })
}

/// Steps (or, after its end, resets) one env, writing its observations into `chunk`.
fn step_one(
    chunk: &mut [u8],
    env: &mut env::MultiCarRacing,
    needs_reset: &mut bool,
    acts: &[Action],
    out: &mut Out,
) {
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
}

impl CoreVectorEnv {
    /// The infos as little-endian bytes for numpy: `step` (i64 per env), `tiles_visited` (i64 per
    /// car), `returns` (f64 per car), `reset` (u8 per env).
    fn infos<'py>(&self, py: Python<'py>, outs: &[Out]) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let steps: Vec<i64> = outs.iter().map(|o| o.step as i64).collect();
        let tiles: Vec<i64> = outs
            .iter()
            .flat_map(|o| o.tiles.iter().map(|&t| t as i64))
            .collect();
        let returns: Vec<f64> = outs
            .iter()
            .flat_map(|o| o.returns.iter().copied())
            .collect();
        let reset: Vec<u8> = outs.iter().map(|o| o.reset as u8).collect();
        d.set_item(intern!(py, "step"), le_bytes(py, &steps, i64::to_le_bytes)?)?;
        d.set_item(
            intern!(py, "tiles_visited"),
            le_bytes(py, &tiles, i64::to_le_bytes)?,
        )?;
        d.set_item(
            intern!(py, "returns"),
            le_bytes(py, &returns, f64::to_le_bytes)?,
        )?;
        d.set_item(intern!(py, "reset"), PyByteArray::new(py, &reset))?;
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

/// Bytes one env takes once reset, a bound on what was measured (docs/experiments.md#vector-env-memory):
/// its physics world and buffers, and each car's body and 96×96×3 observation.
fn env_bytes(num_agents: usize) -> u64 {
    400_000 + 150_000 * num_agents as u64
}

/// `MemAvailable` of `/proc/meminfo` in bytes, where the system says.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A `MemoryError` with the figures when `num_envs` envs would not fit in `available` bytes, before
/// anything is allocated (an OOM kill takes the interpreter with it).
#[pyfunction]
#[pyo3(signature = (num_envs, num_agents, available))]
pub fn _fits_in_memory(num_envs: usize, num_agents: usize, available: Option<u64>) -> PyResult<()> {
    fits_in_memory(num_envs, num_agents, available)
}

fn fits_in_memory(num_envs: usize, num_agents: usize, available: Option<u64>) -> PyResult<()> {
    let need = (num_envs as u64).saturating_mul(env_bytes(num_agents));
    match available {
        Some(avail) if need > avail => Err(PyMemoryError::new_err(format!(
            "VectorEnv(num_envs={num_envs}, num_agents={num_agents}) needs about {:.1} GB ({:.2} MB per env), and this machine has {:.1} GB available: use at most {} envs",
            need as f64 / 1e9,
            env_bytes(num_agents) as f64 / 1e6,
            avail as f64 / 1e9,
            avail / env_bytes(num_agents)
        ))),
        _ => Ok(()),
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
            let config = env_config(num_agents, max_steps, direction, start_order)?;
            fits_in_memory(num_envs, num_agents, available_memory())?;
            let threads = match threads {
                None => Threads::Global,
                Some(0) => {
                    return Err(PyValueError::new_err(
                        "threads must be at least 1, or None for one per core",
                    ));
                }
                Some(1) => Threads::Caller,
                Some(k) => Threads::Pool(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(k)
                        .build()
                        .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?,
                ),
            };
            Ok(CoreVectorEnv {
                vec: VecEnv::new(config, num_envs).map_err(env_err)?,
                threads,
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
            let threads = &self.threads;
            let vec = &mut self.vec;
            let results = py.detach(|| match threads {
                Threads::Caller => vec
                    .envs
                    .iter_mut()
                    .zip(&per_env)
                    .map(|(e, s)| e.reset(*s))
                    .collect(),
                Threads::Pool(p) => p.install(|| vec.reset(&per_env)),
                Threads::Global => vec.reset(&per_env),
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
        // The env's own checks, made for every env before any steps, so that a rejected step
        // changes none of them.
        for (k, act) in flat.iter().enumerate() {
            let fields = [("steer", act.steer), ("gas", act.gas), ("brake", act.brake)];
            for (i, (field, v)) in fields.into_iter().enumerate() {
                let (low, high) = (env::ACTION_LOW[i], env::ACTION_HIGH[i]);
                if !v.is_finite() {
                    return Err(crate::errors::InvalidActionError::new_err(format!(
                        "actions[{}, {}] has a non-finite {field} ({v}); actions must be finite numbers",
                        k / a,
                        k % a
                    )));
                }
                if !(low..=high).contains(&v) {
                    return Err(crate::errors::InvalidActionError::new_err(format!(
                        "actions[{}, {}] has {field} = {v}, outside [{low}, {high}] (the action box: steer in [-1, 1], gas and brake in [0, 1]); clip it before stepping",
                        k / a,
                        k % a
                    )));
                }
            }
        }
        let per_env: Vec<&[Action]> = flat.chunks_exact(a).collect();
        let result = guard(|| {
            let mut raised: Option<PyErr> = None;
            let mut outs = vec![Out::default(); n];
            // Every chunk is written, or its env reports an error and the array is dropped unseen.
            let obs = bytearray_filled(py, n * a * OBS_LEN, |buf| {
                let threads = &self.threads;
                let envs = &mut self.vec.envs;
                let needs = &mut self.needs_reset;
                let outs = &mut outs;
                let per = a * OBS_LEN;
                let mut work = move |parallel: bool| {
                    if parallel {
                        buf.par_chunks_mut(per)
                            .zip(envs.par_iter_mut())
                            .zip(needs.par_iter_mut())
                            .zip(per_env.par_iter())
                            .zip(outs.par_iter_mut())
                            .for_each(|((((chunk, env), nr), acts), out)| {
                                step_one(chunk, env, nr, acts, out)
                            });
                    } else {
                        for ((((chunk, env), nr), acts), out) in buf
                            .chunks_mut(per)
                            .zip(envs.iter_mut())
                            .zip(needs.iter_mut())
                            .zip(per_env.iter())
                            .zip(outs.iter_mut())
                        {
                            step_one(chunk, env, nr, acts, out);
                        }
                    }
                };
                // A step is all or nothing: a Ctrl-C during it lets it finish, and the wrapper
                // raises the KeyboardInterrupt with the step's result on it.
                let step = || match threads {
                    Threads::Caller => work(false),
                    Threads::Pool(p) => p.install(|| work(true)),
                    Threads::Global => work(true),
                };
                // A few envs step in about a millisecond: no helper thread for them.
                raised = if n >= SIGNALS_DURING_STEP {
                    crate::signals::run(py, step).1
                } else {
                    crate::signals::run_short(py, step).1
                };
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
            let rew = le_bytes(py, &rewards, f32::to_le_bytes)?;
            let term: Vec<u8> = outs.iter().map(|o| o.terminated as u8).collect();
            let trunc: Vec<u8> = outs.iter().map(|o| o.truncated as u8).collect();
            let (term, trunc) = (PyByteArray::new(py, &term), PyByteArray::new(py, &trunc));
            let raised = raised.map(|e| e.into_value(py).into_any());
            Ok((obs, rew, term, trunc, self.infos(py, &outs)?, raised))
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
        match &self.threads {
            Threads::Caller => 1,
            Threads::Pool(p) => p.current_num_threads(),
            Threads::Global => rayon::current_num_threads(),
        }
    }
}
