//! Agents for Python: any harness agent spec (`random`, `pure-pursuit:…`, `racer`,
//! `checkpoint:DIR[@N]`, `external:CMD`) as `CoreAgent`, and `race`, one race between spec strings
//! and Python callables through the harness's own `run_race` (so it returns what
//! `harness race --json` prints).

use crate::convert::{state_from_py, state_to_py};
use crate::core_env::CoreEnv;
use crate::errors::{AgentSpecError, guard};
use arena::race::{DirectionChoice, RaceSetup, StartChoice};
use baselines::{
    Agent, AgentError, AgentKind, AgentSpec, LabeledSpec, Observation, RaceInfo, Registry,
};
use env::{Action, Direction, OBS_LEN, Track};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyTuple};
use std::sync::{Arc, Mutex, OnceLock};

/// The harness's registry (the baselines' kinds and `checkpoint:`), built once.
pub fn registry() -> &'static Registry {
    static R: OnceLock<Registry> = OnceLock::new();
    R.get_or_init(arena::race::default_registry)
}

/// What a pixel-only agent reset without an env is told about the track (it never reads it).
fn placeholder_track() -> &'static Track {
    static T: OnceLock<Track> = OnceLock::new();
    T.get_or_init(|| env::track::Track::generate(&mut env::seeding::GymRng::new(0)))
}

fn spec_err(e: baselines::AgentError) -> PyErr {
    AgentSpecError::new_err(e.0)
}

struct Race {
    track: Track,
    car: usize,
    num_agents: usize,
}

#[pyclass(module = "mcr_bench._core")]
pub struct CoreAgent {
    spec: AgentSpec,
    agent: Mutex<Box<dyn Agent>>,
    race: Option<Race>,
}

#[pymethods]
impl CoreAgent {
    #[new]
    fn new(spec: &str) -> PyResult<Self> {
        guard(|| {
            // `LABEL@SPEC` as the CLI and `race()` take it; the label names nothing here.
            let spec = LabeledSpec::parse(spec).map_err(spec_err)?.spec;
            let agent = registry().build(&spec).map_err(spec_err)?;
            Ok(CoreAgent {
                spec,
                agent: Mutex::new(agent),
                race: None,
            })
        })
    }

    #[getter]
    fn spec(&self) -> String {
        self.spec.to_string()
    }

    #[getter]
    fn uses_state(&self) -> bool {
        self.agent.lock().unwrap().uses_state()
    }

    #[getter]
    fn uses_pixels(&self) -> bool {
        self.agent.lock().unwrap().uses_pixels()
    }

    /// Starts a race: `seed` is the agent's own seed, `car` its car index, `env` (a `CoreEnv`,
    /// already reset) the race whose track and direction it learns; without `env` only agents that
    /// do not read the state may be reset.
    #[pyo3(signature = (seed, car, num_agents, env = None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seed: u64,
        car: usize,
        num_agents: usize,
        env: Option<PyRef<'_, CoreEnv>>,
    ) -> PyResult<()> {
        guard(|| {
            if car >= num_agents {
                return Err(PyValueError::new_err(format!(
                    "car {car} is not one of the race's {num_agents} cars (0..{num_agents})"
                )));
            }
            let (track, direction) = match &env {
                Some(e) => {
                    let e = e.env();
                    if e.num_agents() != num_agents {
                        return Err(PyValueError::new_err(format!(
                            "num_agents={num_agents} but the env has {} cars",
                            e.num_agents()
                        )));
                    }
                    (e.track().clone(), e.state().direction)
                }
                None => {
                    if self.agent.lock().unwrap().uses_state() {
                        return Err(PyValueError::new_err(format!(
                            "agent `{}` reads the track and the state: pass env= (the env it races in, after its reset)",
                            self.spec
                        )));
                    }
                    (placeholder_track().clone(), Direction::Ccw)
                }
            };
            let agent = self.agent.get_mut().unwrap();
            py.detach(|| {
                agent.try_reset(
                    seed,
                    &RaceInfo {
                        car,
                        num_agents,
                        track: &track,
                        direction,
                    },
                )
            })
            .map_err(|e| PyRuntimeError::new_err(format!("agent `{}`: {}", self.spec, e.0)))?;
            self.race = Some(Race {
                track,
                car,
                num_agents,
            });
            Ok(())
        })
    }

    /// The action for the next step from the car's observation (96·96·3 bytes), the state dict
    /// (required when `uses_state`), and optionally every car's observation and the previous
    /// actions (what the `joint` method conditions on) → (steer, gas, brake).
    #[pyo3(signature = (observation, state = None, all_observations = None, prev_actions = None))]
    fn act(
        &mut self,
        py: Python<'_>,
        observation: &[u8],
        state: Option<Bound<'_, PyAny>>,
        all_observations: Option<Vec<Vec<u8>>>,
        prev_actions: Option<Vec<(f64, f64, f64)>>,
    ) -> PyResult<(f64, f64, f64)> {
        guard(|| {
            let Some(race) = &self.race else {
                return Err(PyRuntimeError::new_err(format!(
                    "agent `{}`: call reset(seed, car, num_agents, env=...) before act()",
                    self.spec
                )));
            };
            if observation.len() != OBS_LEN {
                return Err(PyValueError::new_err(format!(
                    "observation must be 96x96x3 uint8 ({OBS_LEN} bytes), got {} bytes",
                    observation.len()
                )));
            }
            let agent = self.agent.get_mut().unwrap();
            let state = match (state, agent.uses_state()) {
                (Some(s), true) => Some(state_from_py(&s)?),
                (None, true) => {
                    return Err(PyValueError::new_err(format!(
                        "agent `{}` reads the privileged state: pass state=infos[agent][\"state\"]",
                        self.spec
                    )));
                }
                (_, false) => None,
            };
            if let Some(s) = &state
                && s.cars.len() != race.num_agents
            {
                return Err(PyValueError::new_err(format!(
                    "state has {} cars but the agent was reset for {}",
                    s.cars.len(),
                    race.num_agents
                )));
            }
            let n = race.num_agents;
            let all = match all_observations {
                Some(v) => {
                    if v.len() != n || v.iter().any(|o| o.len() != OBS_LEN) {
                        return Err(PyValueError::new_err(format!(
                            "all_observations must hold {n} observations of 96x96x3 uint8"
                        )));
                    }
                    v
                }
                None => {
                    let mut v = vec![Vec::new(); n];
                    v[race.car] = observation.to_vec();
                    v
                }
            };
            let prev: Vec<Action> = match prev_actions {
                Some(p) => {
                    if p.len() != n {
                        return Err(PyValueError::new_err(format!(
                            "prev_actions must hold {n} actions (one per car), got {}",
                            p.len()
                        )));
                    }
                    p.into_iter()
                        .map(|(s, g, b)| Action::new(s, g, b))
                        .collect()
                }
                None => vec![Action::default(); n],
            };
            let track = &race.track;
            let car = race.car;
            let a = py
                .detach(|| {
                    agent.try_act(&Observation {
                        car,
                        pixels: observation,
                        state: state.as_ref(),
                        track,
                        all_pixels: &all,
                        prev_actions: &prev,
                    })
                })
                .map_err(|e| PyRuntimeError::new_err(format!("agent `{}`: {}", self.spec, e.0)))?;
            Ok((a.steer, a.gas, a.brake))
        })
    }
}

/// A Python callable as a harness agent: `adapter(observation_bytearray, state_dict)` returns
/// (steer, gas, brake). An exception (or a bad action) ends the race, and `race` raises it as it
/// was raised.
struct CallableAgent {
    adapter: Py<PyAny>,
    error: CallableError,
}

impl Agent for CallableAgent {
    fn reset(&mut self, _seed: u64, _race: &RaceInfo<'_>) {}

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        self.try_act(obs)
            .unwrap_or(Action::new(f64::NAN, f64::NAN, f64::NAN))
    }

    fn try_act(&mut self, obs: &Observation<'_>) -> Result<Action, AgentError> {
        let r = Python::attach(|py| -> PyResult<(f64, f64, f64)> {
            let pixels = PyByteArray::new(py, obs.pixels);
            // The state as the env's infos give it, plus the car this agent drives.
            let state = match obs.state {
                Some(s) => {
                    let d = state_to_py(py, s)?;
                    d.set_item("car", obs.car)?;
                    d.into_any()
                }
                None => py.None().into_bound(py),
            };
            self.adapter.bind(py).call1((pixels, state))?.extract()
        });
        match r {
            Ok((s, g, b)) => Ok(Action::new(s, g, b)),
            Err(e) => {
                let msg = e.to_string();
                self.error.lock().unwrap().get_or_insert(e);
                Err(AgentError(format!("the Python callable failed: {msg}")))
            }
        }
    }

    fn uses_pixels(&self) -> bool {
        true
    }

    fn uses_state(&self) -> bool {
        true
    }
}

fn direction_choice(d: &str) -> PyResult<DirectionChoice> {
    match d {
        "ccw" => Ok(DirectionChoice::Ccw),
        "cw" => Ok(DirectionChoice::Cw),
        "random" => Ok(DirectionChoice::Random),
        other => Err(PyValueError::new_err(format!(
            "direction must be \"ccw\", \"cw\" or \"random\" (drawn from the track seed); got {other:?}"
        ))),
    }
}

fn start_choice(s: &str) -> PyResult<StartChoice> {
    match s {
        "identity" => Ok(StartChoice::Identity),
        "random" => Ok(StartChoice::Random),
        other => Err(PyValueError::new_err(format!(
            "start_order must be \"identity\" (car i in grid slot i) or \"random\"; got {other:?}"
        ))),
    }
}

/// An error a Python callable raised during a race, kept to be raised as it was.
pub type CallableError = Arc<Mutex<Option<PyErr>>>;

/// `registry` with the kind `python:KEY`: the callable `adapters` holds under KEY, each
/// `adapter(observation_bytearray, state_dict) -> (steer, gas, brake)`. The first exception a
/// callable raises lands in the returned slot (and ends its race).
pub fn with_callables(
    mut registry: Registry,
    adapters: std::collections::BTreeMap<String, Py<PyAny>>,
) -> (Registry, CallableError) {
    let error: CallableError = Arc::new(Mutex::new(None));
    let adapters = Arc::new(adapters);
    let slot = error.clone();
    registry.register(AgentKind {
        name: "python".into(),
        usage: "python:KEY".into(),
        about: "a Python callable passed to mcr_bench.race or mcr_bench.compare".into(),
        factory: Arc::new(move |spec| {
            let key = spec.arg.as_deref().unwrap_or("");
            let adapter = adapters.get(key).ok_or_else(|| {
                AgentError(format!(
                    "python:{key}: no such Python callable in this call (python: agents are the callables passed to mcr_bench.race or mcr_bench.compare)"
                ))
            })?;
            let adapter = Python::attach(|py| adapter.clone_ref(py));
            Ok(Box::new(CallableAgent {
                adapter,
                error: slot.clone(),
            }))
        }),
    });
    (registry, error)
}

/// One race, as `harness race --json` runs it: `entries[i]` drives car i, each a spec string
/// (`SPEC` or `LABEL@SPEC`) or a `(label, adapter)` tuple for a Python callable. Agent seeds are
/// `agent_seed(seed, 0, 0, car)` as in `harness race --seed`. Returns the result as JSON.
#[pyfunction]
#[pyo3(signature = (entries, track_seed, max_steps = 1000, direction = "ccw", start_order = "identity", seed = 0))]
pub fn race_json(
    py: Python<'_>,
    entries: Vec<Bound<'_, PyAny>>,
    track_seed: u64,
    max_steps: u32,
    direction: &str,
    start_order: &str,
    seed: u64,
) -> PyResult<String> {
    guard(|| {
        if entries.is_empty() {
            return Err(PyValueError::new_err("a race needs at least one agent"));
        }
        if entries.len() > env::config::MAX_AGENTS {
            return Err(PyValueError::new_err(format!(
                "at most {} cars race, got {}",
                env::config::MAX_AGENTS,
                entries.len()
            )));
        }
        if max_steps == 0 {
            return Err(PyValueError::new_err(
                "max_steps must be at least 1 (default 1000)",
            ));
        }
        let direction = direction_choice(direction)?;
        let start_order = start_choice(start_order)?;
        let registry = registry().clone();
        // Each callable under its car's index, the key of its `python:` spec.
        let mut adapters = std::collections::BTreeMap::new();
        let mut agents: Vec<(String, AgentSpec)> = Vec::new();
        for (i, e) in entries.iter().enumerate() {
            if let Ok(s) = e.extract::<String>() {
                let l = LabeledSpec::parse(&s).map_err(spec_err)?;
                registry.check_spec(&l.spec).map_err(spec_err)?;
                agents.push((l.label, l.spec));
            } else if let Ok(t) = e.cast::<PyTuple>()
                && t.len() == 2
            {
                let label: String = t.get_item(0)?.extract()?;
                adapters.insert(i.to_string(), t.get_item(1)?.unbind());
                agents.push((
                    label,
                    AgentSpec {
                        name: "python".into(),
                        arg: Some(i.to_string()),
                    },
                ));
            } else {
                return Err(PyValueError::new_err(format!(
                    "agents[{i}] must be a spec string or a callable"
                )));
            }
        }
        let (registry, error) = with_callables(registry, adapters);
        let setup = RaceSetup {
            track_seed,
            direction,
            start_order,
            agent_seeds: (0..agents.len())
                .map(|c| arena::race::agent_seed(seed, 0, 0, c as u64))
                .collect(),
            max_steps,
        };
        let (result, raised) = crate::signals::run(py, || {
            arena::race::run_race(&registry, &agents, &setup, None)
        });
        // Ctrl-C (or another signal handler's exception) ends the race at its next step.
        if let Some(e) = raised {
            return Err(e);
        }
        if let Some(e) = error.lock().unwrap().take() {
            return Err(e);
        }
        let result = result.map_err(crate::errors::race_err)?;
        serde_json::to_string(&result).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    })
}
