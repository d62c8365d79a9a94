//! `random[:seed=N]`: uniform actions in the action box (steer [−1, 1], gas [0, 1], brake [0, 1]).

use crate::seed::{mix, unit_f64};
use crate::{Agent, AgentKind, Observation, RaceInfo};
use env::Action;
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
        self.rng = ChaCha8Rng::seed_from_u64(mix(&[self.seed, seed]));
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
