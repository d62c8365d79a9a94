//! `random[:seed=N]`: uniform actions in the action box (steer [−1, 1], gas [0, 1], brake [0, 1]).

use crate::{Agent, AgentKind, Observation, RaceInfo};
use env::Action;
use foundation::seeds::{random_agent, unit_f64};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::sync::Arc;

/// Uniform random actions. Its stream is seeded from (its own `seed` parameter, the race seed the
/// harness passes to `reset`), so `random:seed=3` and `random:seed=4` are different opponents and
/// every race of either replays exactly.
pub struct RandomAgent {
    seed: u64,
    rng: ChaCha8Rng,
}

impl RandomAgent {
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Agent for RandomAgent {
    fn reset(&mut self, seed: u64, _race: &RaceInfo<'_>) {
        self.rng = ChaCha8Rng::seed_from_u64(random_agent(self.seed, seed));
    }
    fn act(&mut self, _obs: &Observation<'_>) -> Action {
        let steer = unit_f64(self.rng.next_u64()) * 2.0 - 1.0;
        let gas = unit_f64(self.rng.next_u64());
        let brake = unit_f64(self.rng.next_u64());
        Action::new(steer, gas, brake)
    }
    fn uses_pixels(&self) -> bool {
        false
    }
}

pub fn kind() -> AgentKind {
    AgentKind {
        name: "random".into(),
        usage: "random[:seed=0]".into(),
        about: "uniform random actions in the action box".into(),
        factory: Arc::new(|spec| {
            let p = spec.params(&[("seed", "0")])?;
            Ok(Box::new(RandomAgent::new(p.u64("seed", 0)?)))
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn actions(param_seed: u64, race_seed: u64) -> Vec<Action> {
        let track = env::Track::from_points(
            (0..40)
                .map(|i| {
                    let a = i as f64 / 40.0 * std::f64::consts::TAU;
                    env::TrackPoint {
                        alpha: a,
                        beta: a,
                        x: 100.0 * a.cos(),
                        y: 100.0 * a.sin(),
                    }
                })
                .collect(),
            1,
        );
        let mut r = RandomAgent::new(param_seed);
        r.reset(
            race_seed,
            &RaceInfo {
                car: 0,
                num_agents: 1,
                track: &track,
                direction: env::Direction::Ccw,
            },
        );
        let obs = Observation {
            car: 0,
            pixels: &[],
            state: None,
            track: &track,
            all_pixels: &[],
            prev_actions: &[],
        };
        (0..200).map(|_| r.act(&obs)).collect()
    }

    #[test]
    fn seeded_uniform_in_the_box() {
        let a = actions(3, 10);
        assert_eq!(a, actions(3, 10));
        assert_ne!(a, actions(4, 10));
        assert_ne!(a, actions(3, 11));
        assert!(a.iter().all(|x| (-1.0..=1.0).contains(&x.steer)
            && (0.0..1.0).contains(&x.gas)
            && (0.0..1.0).contains(&x.brake)));
        let mean_steer = a.iter().map(|x| x.steer).sum::<f64>() / a.len() as f64;
        assert!(mean_steer.abs() < 0.15, "{mean_steer}");
        assert!(a.iter().any(|x| x.steer < -0.5) && a.iter().any(|x| x.steer > 0.5));
    }
}
