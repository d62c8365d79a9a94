//! Many envs stepped across rayon threads. Each env is independent and deterministic, so results are
//! identical to stepping each alone, for any thread count.

use crate::config::EnvConfig;
use crate::env::{Action, MultiCarRacing, StepResult};
use crate::error::EnvError;
use rayon::prelude::*;

pub struct VecEnv {
    pub envs: Vec<MultiCarRacing>,
}

impl VecEnv {
    pub fn new(config: EnvConfig, count: usize) -> Result<Self, EnvError> {
        Ok(VecEnv {
            envs: (0..count)
                .map(|_| MultiCarRacing::new(config.clone()))
                .collect::<Result<_, _>>()?,
        })
    }

    /// Resets env i with `seeds[i]`.
    pub fn reset(&mut self, seeds: &[Option<u64>]) -> Vec<Result<Vec<Vec<u8>>, EnvError>> {
        self.envs
            .par_iter_mut()
            .zip(seeds.par_iter())
            .map(|(e, s)| e.reset(*s))
            .collect()
    }

    /// Steps env i with `actions[i]` (one action per car).
    pub fn step(&mut self, actions: &[Vec<Action>]) -> Vec<Result<StepResult, EnvError>> {
        self.envs
            .par_iter_mut()
            .zip(actions.par_iter())
            .map(|(e, a)| e.step(a))
            .collect()
    }
}
