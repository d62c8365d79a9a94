//! `pure-pursuit[:k=6,gain=2,speed=30,gas=0.3]`, defined exactly as issue 3 states (all in f64):
//! before each step, on the state after the previous step, p = hull position; k = nearest
//! centreline point (lowest index on ties); q = point (k + K) mod T; desired = atan2(−(q.x − p.x),
//! q.y − p.y); e = ((angle − desired + π) rem_euclid 2π) − π; steer = clamp(gain·e, −1, 1);
//! gas = `gas` if speed < `speed` else 0; brake 0.
//!
//! The definition looks K points ahead in index order, which is the driving direction of a CCW
//! race. In a CW race the cars drive against index order (multicar-racing spec §4), so there we
//! look at (k − K) mod T; CCW races follow the definition to the letter.

use crate::geometry::{heading_to, loop_index, wrap_diff};
use crate::{Agent, AgentKind, Observation, RaceInfo};
use env::{Action, Direction};
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq)]
pub struct PurePursuit {
    pub k: usize,
    pub gain: f64,
    pub speed: f64,
    pub gas: f64,
    car: usize,
    step: i64,
}

impl PurePursuit {
    pub fn new(k: usize, gain: f64, speed: f64, gas: f64) -> Self {
        Self {
            k,
            gain,
            speed,
            gas,
            car: 0,
            step: k as i64,
        }
    }

    /// The action for car `car` of `state` on `track`, by the definition above.
    pub fn control(&self, state: &env::RaceState, track: &env::Track, car: usize) -> Action {
        let c = &state.cars[car];
        let p = c.position;
        let k = track.nearest_point(p);
        let q = &track.points[loop_index(k, self.step, track.points.len())];
        let desired = heading_to(p, [q.x, q.y]);
        let e = wrap_diff(c.angle, desired);
        let steer = (self.gain * e).clamp(-1.0, 1.0);
        let gas = if c.speed < self.speed { self.gas } else { 0.0 };
        Action::new(steer, gas, 0.0)
    }
}

impl Agent for PurePursuit {
    fn reset(&mut self, _seed: u64, race: &RaceInfo<'_>) {
        self.car = race.car;
        self.step = match race.direction {
            Direction::Ccw => self.k as i64,
            Direction::Cw => -(self.k as i64),
        };
    }
    fn act(&mut self, obs: &Observation<'_>) -> Action {
        let state = obs
            .state
            .expect("pure-pursuit declares uses_state, so the harness passes the state");
        self.control(state, obs.track, self.car)
    }
    fn uses_pixels(&self) -> bool {
        false
    }
    fn uses_state(&self) -> bool {
        true
    }
}

pub fn kind() -> AgentKind {
    AgentKind {
        name: "pure-pursuit".into(),
        usage: "pure-pursuit[:k=6,gain=2,speed=30,gas=0.3]".into(),
        about: "steers at the centreline point k ahead, constant gas below a speed".into(),
        factory: Arc::new(|spec| {
            let p = spec.params(&[("k", "6"), ("gain", "2"), ("speed", "30"), ("gas", "0.3")])?;
            Ok(Box::new(PurePursuit::new(
                p.usize("k", 6)?,
                p.f64("gain", 2.0)?,
                p.f64("speed", 30.0)?,
                p.f64_in("gas", 0.3, 0.0, 1.0)?,
            )))
        }),
    }
}
