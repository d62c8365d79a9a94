//! `CoreEnv`: one `MultiCarRacing` behind the Python `parallel_env`, AEC and Gymnasium forms. The
//! Python layer checks arguments and names; this layer steps the env with the GIL released and hands
//! back observations as one `bytearray` (numpy wraps it without a copy).

use crate::convert::{
    actions_from_list, bytearray_filled, direction_name, env_config, state_to_py, track_to_py,
};
use crate::errors::{RustPanicError, env_err, guard};
use env::{MultiCarRacing, OBS_LEN};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyByteArray, PyDict, PyFloat, PyInt, PyList, PyTuple, PyType};

static NDARRAY: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static UINT8: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// What `step` returns: (observations, rewards, terminated, truncated, state).
type StepOut<'py> = (
    Bound<'py, PyByteArray>,
    Vec<f64>,
    bool,
    bool,
    Bound<'py, PyDict>,
);

#[pyclass(module = "mcr_bench._core")]
pub struct CoreEnv {
    pub(crate) env: MultiCarRacing,
    /// Set when a panic left the env in an unknown state; cleared by `reset`.
    poisoned: bool,
}

/// The observations of every car, concatenated (car-major, HWC), as a new bytearray.
pub fn obs_bytearray<'py>(py: Python<'py>, obs: &[Vec<u8>]) -> PyResult<Bound<'py, PyByteArray>> {
    if obs.iter().any(|o| o.len() != OBS_LEN) {
        return Err(RustPanicError::new_err("the env returned no observations"));
    }
    bytearray_filled(py, obs.len() * OBS_LEN, |buf| {
        for (chunk, o) in buf.chunks_exact_mut(OBS_LEN).zip(obs) {
            chunk.copy_from_slice(o);
        }
    })
}

impl CoreEnv {
    fn check(&self) -> PyResult<()> {
        if self.poisoned {
            return Err(RustPanicError::new_err(
                "an earlier internal error left this env in an unknown state; call reset()",
            ));
        }
        Ok(())
    }

    pub fn env(&self) -> &MultiCarRacing {
        &self.env
    }
}

#[pymethods]
impl CoreEnv {
    #[new]
    #[pyo3(signature = (num_agents = 2, max_steps = 1000, direction = None, start_order = None))]
    fn new(
        num_agents: usize,
        max_steps: u32,
        direction: Option<&str>,
        start_order: Option<&str>,
    ) -> PyResult<Self> {
        guard(|| {
            let config = env_config(num_agents, max_steps, direction, start_order)?;
            Ok(CoreEnv {
                env: MultiCarRacing::new(config).map_err(env_err)?,
                poisoned: false,
            })
        })
    }

    /// Resets with `seed` (gym semantics: `None` continues the env's streams) → (observations,
    /// state).
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyByteArray>, Bound<'py, PyDict>)> {
        let out = guard(|| {
            let env = &mut self.env;
            let obs = py.detach(|| env.reset(seed)).map_err(env_err)?;
            Ok((
                obs_bytearray(py, &obs)?,
                state_to_py(py, &self.env.state())?,
            ))
        });
        self.poisoned = out
            .as_ref()
            .is_err_and(|e| e.is_instance_of::<RustPanicError>(py));
        out
    }

    /// One step from `actions` (a flat list of 3 numbers per car: steer, gas, brake) →
    /// (observations, rewards, terminated, truncated, state). A rejected step changes nothing.
    fn step<'py>(&mut self, py: Python<'py>, actions: Vec<f64>) -> PyResult<StepOut<'py>> {
        self.check()?;
        let actions = actions_from_list(&actions, self.env.num_agents())?;
        let env = &mut self.env;
        let r = guard(|| py.detach(|| env.step(&actions)).map_err(env_err));
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                if e.is_instance_of::<RustPanicError>(py) {
                    self.poisoned = true;
                }
                return Err(e);
            }
        };
        guard(|| {
            Ok((
                obs_bytearray(py, &r.observations)?,
                r.rewards,
                r.terminated[0],
                r.truncated[0],
                state_to_py(py, &self.env.state())?,
            ))
        })
    }

    /// The PettingZoo step's fast path: `actions` (a dict holding an ndarray of 3 real numbers for
    /// each of `agents`, in car order) → (observations, rewards, terminations, truncations, infos),
    /// the five dicts of `ParallelEnv.step`, or `None` when the input is anything else (the Python
    /// layer then checks it and raises, or steps with what it converted). Observations are views of
    /// one new array; every agent's info is `{"state": state}` with one state dict.
    fn step_agents<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyDict>,
        agents: &Bound<'py, PyList>,
    ) -> PyResult<Option<Bound<'py, PyTuple>>> {
        self.check()?;
        let n = self.env.num_agents();
        if agents.len() != n || actions.len() != n {
            return Ok(None);
        }
        let ndarray = NDARRAY.import(py, "numpy", "ndarray")?;
        let mut flat = Vec::with_capacity(3 * n);
        for name in agents.iter() {
            let Some(a) = actions.get_item(&name)? else {
                return Ok(None);
            };
            if !a.get_type().is(ndarray) {
                return Ok(None);
            }
            let l = a.call_method0(intern!(py, "tolist"))?;
            let Ok(l) = l.cast_into::<PyList>() else {
                return Ok(None);
            };
            if l.len() != 3 {
                return Ok(None);
            }
            for v in l.iter() {
                // Exactly float or int: bool, complex, str or a nested list take the checked path.
                let x = if let Ok(f) = v.cast_exact::<PyFloat>() {
                    f.value()
                } else if v.is_exact_instance_of::<PyInt>() {
                    v.extract::<f64>()?
                } else {
                    return Ok(None);
                };
                if !x.is_finite() {
                    return Ok(None);
                }
                flat.push(x);
            }
        }
        let (obs, rewards, terminated, truncated, state) = self.step(py, flat)?;
        let shape = (n, env::OBS_H, env::OBS_W, env::OBS_C);
        let uint8 = UINT8.get_or_try_init(py, || -> PyResult<_> {
            Ok(py
                .import("numpy")?
                .getattr("dtype")?
                .call1(("uint8",))?
                .unbind())
        })?;
        let arr = ndarray.call1((shape, uint8.bind(py), obs))?;
        let (o, r, te, tr, inf) = (
            PyDict::new(py),
            PyDict::new(py),
            PyDict::new(py),
            PyDict::new(py),
            PyDict::new(py),
        );
        let state_key = intern!(py, "state");
        for (i, name) in agents.iter().enumerate() {
            o.set_item(&name, arr.get_item(i)?)?;
            r.set_item(&name, rewards[i])?;
            te.set_item(&name, terminated)?;
            tr.set_item(&name, truncated)?;
            let info = PyDict::new(py);
            info.set_item(state_key, &state)?;
            inf.set_item(&name, info)?;
        }
        Ok(Some(PyTuple::new(py, [o, r, te, tr, inf])?))
    }

    /// The privileged state now.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.check()?;
        guard(|| state_to_py(py, &self.env.state()))
    }

    /// The current track (points, n_tiles, attempts, n_kerb_quads).
    fn track<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.check()?;
        guard(|| track_to_py(py, self.env.track()))
    }

    /// The top-down view of the race (the track cropped to its extent, a ring around each car) as
    /// `size × size × 3` RGB bytes.
    fn render_topdown<'py>(
        &self,
        py: Python<'py>,
        size: usize,
    ) -> PyResult<Bound<'py, PyByteArray>> {
        self.check()?;
        guard(|| {
            if !(16..=4096).contains(&size) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "render size must be in 16..=4096 pixels, got {size}"
                )));
            }
            let env = &self.env;
            let canvas = py.detach(|| arena::race::topdown_of_track(env, size));
            Ok(PyByteArray::new(py, &canvas.data))
        })
    }

    #[getter]
    fn num_agents(&self) -> usize {
        self.env.num_agents()
    }

    #[getter]
    fn is_over(&self) -> bool {
        self.env.is_over()
    }

    #[getter]
    fn direction(&self) -> &'static str {
        direction_name(self.env.state().direction)
    }

    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.config().max_episode_steps
    }
}
