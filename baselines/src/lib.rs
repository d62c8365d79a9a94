//! Agents that race in the env: the [`Agent`] trait, agent spec strings and their registry, and the
//! scripted baselines (`random`, `pure-pursuit`, `racer`).
//!
//! Learning agents (the DLC crate's `checkpoint:PATH`) plug in through the same trait: the harness
//! registers a factory for them in a [`Registry`], so this crate never depends on them.

pub mod agent;
pub mod external;
pub mod geometry;
#[cfg(target_os = "linux")]
pub mod guardian;
pub mod pure_pursuit;
pub mod racer;
pub mod random;
pub mod spec;

pub use agent::{Agent, Observation, RaceInfo};
pub use pure_pursuit::PurePursuit;
pub use racer::Racer;
pub use random::RandomAgent;
pub use spec::{
    AgentError, AgentKind, AgentSpec, LabeledSpec, Params, Registry, parse_agent_list,
    parse_labeled_list,
};
