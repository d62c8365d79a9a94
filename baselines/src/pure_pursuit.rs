//! `pure-pursuit[:k=6,gain=2,speed=30,gas=0.3]`, defined as follows (all in f64):
//! before each step, on the state after the previous step, p = hull position; k = nearest
//! centreline point (lowest index on ties); q = point (k + K) mod T; desired = atan2(−(q.x − p.x),
//! q.y − p.y); e = ((angle − desired + π) rem_euclid 2π) − π; steer = clamp(gain·e, −1, 1);
//! gas = `gas` if speed < `speed` else 0; brake 0.
//!
//! The definition looks K points ahead in index order, which is the driving direction of a CCW
//! race. In a CW race the cars drive against index order (docs/env.md#start-grid), so there we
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

#[cfg(test)]
mod tests {
    use super::*;
    use env::{EnvConfig, MultiCarRacing};
    use std::f64::consts::PI;

    /// The definition above written out independently, for one car of a state.
    fn reference(
        state: &env::RaceState,
        track: &env::Track,
        k_ahead: i64,
        gain: f64,
        speed: f64,
        gas: f64,
    ) -> Action {
        let c = &state.cars[0];
        let (px, py) = (c.position[0], c.position[1]);
        let mut k = 0;
        let mut best = f64::INFINITY;
        for (i, q) in track.points.iter().enumerate() {
            let d = (q.x - px) * (q.x - px) + (q.y - py) * (q.y - py);
            if d < best {
                best = d;
                k = i;
            }
        }
        let t = track.points.len() as i64;
        let q = track.points[((k as i64 + k_ahead) % t + t) as usize % t as usize];
        let desired = (-(q.x - px)).atan2(q.y - py);
        let e = ((c.angle - desired + PI).rem_euclid(2.0 * PI)) - PI;
        Action::new(
            (gain * e).clamp(-1.0, 1.0),
            if c.speed < speed { gas } else { 0.0 },
            0.0,
        )
    }

    #[test]
    fn follows_the_definition_and_drives_a_lap_segment() {
        for (seed, dir) in [(1u64, Direction::Ccw), (2, Direction::Cw)] {
            let cfg = EnvConfig {
                num_agents: 1,
                render_observations: false,
                use_random_direction: false,
                direction: dir,
                ..Default::default()
            };
            let mut e = MultiCarRacing::new(cfg).unwrap();
            e.reset(Some(seed)).unwrap();
            let track = e.track().clone();
            let mut a = PurePursuit::new(6, 2.0, 30.0, 0.3);
            a.reset(
                0,
                &RaceInfo {
                    car: 0,
                    num_agents: 1,
                    track: &track,
                    direction: dir,
                },
            );
            let step = if dir == Direction::Ccw { 6 } else { -6 };
            let mut tiles = 0;
            for _ in 0..600 {
                let s = e.state();
                let got = a.control(&s, &track, 0);
                assert_eq!(got, reference(&s, &track, step, 2.0, 30.0, 0.3));
                let r = e.step(&[got]).unwrap();
                tiles = r.info.tiles_visited[0];
                if r.terminated[0] || r.truncated[0] {
                    break;
                }
            }
            // 600 steps at up to 30 m/s cover well over 100 of the ~300 tiles, in either direction.
            assert!(tiles > 100, "seed {seed} {dir:?}: only {tiles} tiles");
        }
    }
}
