//! Typed errors: every variant says what was wrong and what is valid.

use thiserror::Error;

/// What can go wrong when configuring or driving the env. The env stays usable after any of them.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EnvError {
    #[error("num_agents must be at least 1 (got 0)")]
    ZeroAgents,
    #[error("num_agents = {got} is absurd: at most {max} cars are supported")]
    TooManyAgents { got: usize, max: usize },
    #[error("invalid config: {0}")]
    InvalidConfig(String),
    #[error("expected {expected} actions (one per car), got {got}")]
    WrongActionCount { expected: usize, got: usize },
    #[error(
        "action of car {car} has a non-finite {field} ({value}); actions must be finite numbers (steer in [-1, 1], gas and brake in [0, 1])"
    )]
    NonFiniteAction {
        car: usize,
        field: &'static str,
        value: f64,
    },
    #[error(
        "action of car {car} has {field} = {value}, outside [{low}, {high}] (the action box: steer in [-1, 1], gas and brake in [0, 1]); clip it before stepping"
    )]
    ActionOutOfRange {
        car: usize,
        field: &'static str,
        value: f64,
        low: f64,
        high: f64,
    },
    #[error("step() called before reset(): call reset first")]
    NotReset,
    #[error("the episode has ended ({0}); call reset() to start a new race")]
    EpisodeOver(&'static str),
}
