//! The agent interface every racer implements, scripted or learned.

use crate::AgentError;
use env::{Action, Direction, RaceState, Track};

/// What an agent learns about a race when it is reset.
#[derive(Debug, Clone, Copy)]
pub struct RaceInfo<'a> {
    /// This agent's car index in the env (its slot in `actions`, `observations`, `state.cars`).
    pub car: usize,
    pub num_agents: usize,
    /// The centreline and tiles of this race (public knowledge: drawn in every observation).
    pub track: &'a Track,
    pub direction: Direction,
}

/// One decision's input. `pixels` is the car's own 96×96×3 observation (empty when the harness
/// runs without rendering because no agent asked for pixels); `state` is the env's privileged
/// state, given only to agents whose [`Agent::uses_state`] is true.
///
/// `all_pixels[j]` is car j's current observation and `prev_actions[j]` the action car j took at
/// the previous step (all zero before the first step): what the privileged `joint` baseline of the
/// dlc crate conditions on. Honest agents read only their own entry.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    pub car: usize,
    pub pixels: &'a [u8],
    pub state: Option<&'a RaceState>,
    pub track: &'a Track,
    pub all_pixels: &'a [Vec<u8>],
    pub prev_actions: &'a [Action],
}

/// A racer. Deterministic given the seed of [`Agent::reset`]: the harness derives that seed from
/// (master seed, pairing, race index, car), so a race replays exactly on any thread.
pub trait Agent: Send {
    /// Starts a new race. Called after the env's reset, before the first `act`.
    fn reset(&mut self, seed: u64, race: &RaceInfo<'_>);
    /// The action for the next env step, from the observation after the previous one.
    fn act(&mut self, obs: &Observation<'_>) -> Action;
    /// [`Agent::reset`] for an agent that can fail (another process, say): the harness calls this
    /// one, and an error ends the race with it. The default cannot fail.
    fn try_reset(&mut self, seed: u64, race: &RaceInfo<'_>) -> Result<(), AgentError> {
        self.reset(seed, race);
        Ok(())
    }
    /// [`Agent::act`] for an agent that can fail; the harness calls this one.
    fn try_act(&mut self, obs: &Observation<'_>) -> Result<Action, AgentError> {
        Ok(self.act(obs))
    }
    /// Whether `act` reads `obs.pixels`. If no agent of a race does, the harness turns rendering
    /// off (`EnvConfig::render_observations = false`), which is nearly all of the step time.
    fn uses_pixels(&self) -> bool {
        true
    }
    /// Whether `act` reads the privileged `obs.state` (scripted agents do; learned ones must not).
    fn uses_state(&self) -> bool {
        false
    }
}
