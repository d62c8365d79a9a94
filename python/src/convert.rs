//! Rust values ↔ plain Python values: the privileged `RaceState` as nested dicts and lists (the same
//! keys as the `external:` protocol's JSON), the track, actions, and the option strings.

use env::{Action, CarState, Direction, EnvConfig, RaceState, StartOrder, Track};
use pyo3::exceptions::PyValueError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict, PyList};

pub fn direction_name(d: Direction) -> &'static str {
    match d {
        Direction::Ccw => "ccw",
        Direction::Cw => "cw",
    }
}

/// `None` (drawn from the reset seed), `"ccw"` or `"cw"` → (use_random_direction, direction).
pub fn parse_direction(d: Option<&str>) -> PyResult<(bool, Direction)> {
    match d {
        None | Some("random") => Ok((true, Direction::Ccw)),
        Some("ccw") => Ok((false, Direction::Ccw)),
        Some("cw") => Ok((false, Direction::Cw)),
        Some(other) => Err(PyValueError::new_err(format!(
            "direction must be None (drawn from the reset seed), \"ccw\" or \"cw\"; got {other:?}"
        ))),
    }
}

/// `None`/`"random"` (a seeded permutation every reset) or `"identity"` (car i in slot i).
pub fn parse_start_order(s: Option<&str>) -> PyResult<StartOrder> {
    match s {
        None | Some("random") => Ok(StartOrder::Random),
        Some("identity") => Ok(StartOrder::Identity),
        Some(other) => Err(PyValueError::new_err(format!(
            "start_order must be None or \"random\" (a seeded permutation every reset) or \"identity\" (car i in grid slot i); got {other:?}"
        ))),
    }
}

/// The env config of the Python constructors' shared arguments.
pub fn env_config(
    num_agents: usize,
    max_steps: u32,
    direction: Option<&str>,
    start_order: Option<&str>,
) -> PyResult<EnvConfig> {
    let (use_random_direction, direction) = parse_direction(direction)?;
    Ok(EnvConfig {
        num_agents,
        max_episode_steps: max_steps,
        use_random_direction,
        direction,
        start_order: parse_start_order(start_order)?,
        ..EnvConfig::default()
    })
}

fn car_to_py<'py>(py: Python<'py>, c: &CarState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "position"), PyList::new(py, c.position)?)?;
    d.set_item(intern!(py, "angle"), c.angle)?;
    d.set_item(intern!(py, "velocity"), PyList::new(py, c.velocity)?)?;
    d.set_item(intern!(py, "angular_velocity"), c.angular_velocity)?;
    d.set_item(intern!(py, "speed"), c.speed)?;
    d.set_item(intern!(py, "wheel_omega"), PyList::new(py, c.wheel_omega)?)?;
    d.set_item(
        intern!(py, "joint_angles"),
        PyList::new(py, c.joint_angles)?,
    )?;
    d.set_item(
        intern!(py, "wheel_on_road"),
        PyList::new(py, c.wheel_on_road)?,
    )?;
    d.set_item(intern!(py, "tiles_visited"), c.tiles_visited)?;
    d.set_item(intern!(py, "total_reward"), c.total_reward)?;
    d.set_item(intern!(py, "returns"), c.returns)?;
    d.set_item(intern!(py, "driving_backward"), c.driving_backward)?;
    d.set_item(intern!(py, "left_playfield"), c.left_playfield)?;
    d.set_item(intern!(py, "color"), PyList::new(py, c.color)?)?;
    d.set_item(intern!(py, "start_slot"), c.start_slot)?;
    Ok(d)
}

/// The env's `RaceState` as a dict: `cars` (a dict per car), `step`, `n_tiles`, `direction`
/// (`"ccw"`/`"cw"`), `t`.
pub fn state_to_py<'py>(py: Python<'py>, s: &RaceState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let cars = PyList::empty(py);
    for c in &s.cars {
        cars.append(car_to_py(py, c)?)?;
    }
    d.set_item(intern!(py, "cars"), cars)?;
    d.set_item(intern!(py, "step"), s.step)?;
    d.set_item(intern!(py, "n_tiles"), s.n_tiles)?;
    d.set_item(intern!(py, "direction"), direction_name(s.direction))?;
    d.set_item(intern!(py, "t"), s.t)?;
    Ok(d)
}

fn key<'py>(d: &Bound<'py, PyAny>, k: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(k).map_err(|_| {
        PyValueError::new_err(format!(
            "{what} has no key {k:?}; pass the dict the env put in infos[agent][\"state\"]"
        ))
    })
}

fn field<'py, T: for<'a> FromPyObject<'a, 'py>>(
    d: &Bound<'py, PyAny>,
    k: &str,
    what: &str,
) -> PyResult<T> {
    key(d, k, what)?.extract::<T>().map_err(|e| {
        let e: PyErr = e.into();
        PyValueError::new_err(format!("{what}[{k:?}] has the wrong type: {e}"))
    })
}

/// The inverse of [`state_to_py`], for the agents of [`crate::agents`].
pub fn state_from_py(s: &Bound<'_, PyAny>) -> PyResult<RaceState> {
    let what = "state";
    let cars_obj = key(s, "cars", what)?;
    let n: usize = cars_obj.len()?;
    let mut cars = Vec::with_capacity(n);
    for i in 0..n {
        let c = cars_obj.get_item(i)?;
        let w = format!("state[\"cars\"][{i}]");
        cars.push(CarState {
            position: field(&c, "position", &w)?,
            angle: field(&c, "angle", &w)?,
            velocity: field(&c, "velocity", &w)?,
            angular_velocity: field(&c, "angular_velocity", &w)?,
            speed: field(&c, "speed", &w)?,
            wheel_omega: field(&c, "wheel_omega", &w)?,
            joint_angles: field(&c, "joint_angles", &w)?,
            wheel_on_road: field(&c, "wheel_on_road", &w)?,
            tiles_visited: field(&c, "tiles_visited", &w)?,
            total_reward: field(&c, "total_reward", &w)?,
            returns: field(&c, "returns", &w)?,
            driving_backward: field(&c, "driving_backward", &w)?,
            left_playfield: field(&c, "left_playfield", &w)?,
            color: field(&c, "color", &w)?,
            start_slot: field(&c, "start_slot", &w)?,
        });
    }
    let direction: String = field(s, "direction", what)?;
    Ok(RaceState {
        cars,
        step: field(s, "step", what)?,
        n_tiles: field(s, "n_tiles", what)?,
        direction: match direction.as_str() {
            "ccw" => Direction::Ccw,
            "cw" => Direction::Cw,
            other => {
                return Err(PyValueError::new_err(format!(
                    "state[\"direction\"] must be \"ccw\" or \"cw\", got {other:?}"
                )));
            }
        },
        t: field(s, "t", what)?,
    })
}

/// The track as a dict: `points` (a list of `(alpha, beta, x, y)`, the centreline in index order),
/// `n_tiles`, `attempts`, `n_kerb_quads`.
pub fn track_to_py<'py>(py: Python<'py>, t: &Track) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let pts = PyList::empty(py);
    for p in &t.points {
        pts.append((p.alpha, p.beta, p.x, p.y))?;
    }
    d.set_item(intern!(py, "points"), pts)?;
    d.set_item(intern!(py, "n_tiles"), t.n_tiles())?;
    d.set_item(intern!(py, "attempts"), t.attempts)?;
    d.set_item(intern!(py, "n_kerb_quads"), t.kerbs.len())?;
    Ok(d)
}

/// Actions from the little-endian f64 bytes the Python layer packs: `3 · count` values
/// (steer, gas, brake per car).
pub fn actions_from_bytes(b: &[u8], count: usize) -> PyResult<Vec<Action>> {
    if b.len() != count * 3 * 8 {
        return Err(crate::errors::InvalidActionError::new_err(format!(
            "expected {count} actions of 3 float64 values ({} bytes), got {} bytes",
            count * 24,
            b.len()
        )));
    }
    Ok(b.chunks_exact(24)
        .map(|c| {
            let v = |k: usize| f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap());
            Action::new(v(0), v(1), v(2))
        })
        .collect())
}

/// A new bytearray of `len` bytes filled by `fill` (not zeroed first: `fill` must write every byte;
/// the observations are 55 KB a step, and a second pass over them was measurable).
pub fn bytearray_filled<'py>(
    py: Python<'py>,
    len: usize,
    fill: impl FnOnce(&mut [u8]),
) -> PyResult<Bound<'py, PyByteArray>> {
    // SAFETY: PyByteArray_FromStringAndSize(NULL, n) returns a new bytearray with an uninitialised
    // buffer of n bytes (or NULL with an exception set); `fill` initialises all of it before the
    // object is visible to Python, and nothing else holds the buffer meanwhile.
    unsafe {
        let obj = pyo3::ffi::PyByteArray_FromStringAndSize(
            std::ptr::null(),
            len as pyo3::ffi::Py_ssize_t,
        );
        let ba = Bound::from_owned_ptr_or_err(py, obj)?.cast_into_unchecked::<PyByteArray>();
        let buf = pyo3::ffi::PyByteArray_AsString(ba.as_ptr()).cast::<u8>();
        fill(std::slice::from_raw_parts_mut(buf, len));
        Ok(ba)
    }
}

/// Actions from a flat list of `3 · count` numbers (steer, gas, brake per car).
pub fn actions_from_list(v: &[f64], count: usize) -> PyResult<Vec<Action>> {
    if v.len() != count * 3 {
        return Err(crate::errors::InvalidActionError::new_err(format!(
            "expected {count} actions of 3 values ({} numbers), got {}",
            count * 3,
            v.len()
        )));
    }
    Ok(v.chunks_exact(3)
        .map(|c| Action::new(c[0], c[1], c[2]))
        .collect())
}
