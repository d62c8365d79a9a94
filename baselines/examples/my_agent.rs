//! Your own agent in Rust: implement `baselines::Agent`, register it under a name, and race it.
//! This one drives full throttle up to 25 m/s and steers in proportion to its heading error towards
//! the centreline point six ahead, read from the privileged state. It races `racer` once, on track
//! seed 0, and prints both scores.
//!
//!     cargo run -p mcr-baselines --example my_agent

use baselines::geometry::{heading_to, loop_index, wrap_diff};
use baselines::{Agent, AgentKind, AgentSpec, Observation, RaceInfo, Registry};
use env::{Action, Direction, EnvConfig, MultiCarRacing};
use std::sync::Arc;

struct MyAgent {
    ahead: i64,
}

impl Agent for MyAgent {
    fn reset(&mut self, _seed: u64, race: &RaceInfo<'_>) {
        // A CW race drives against the centreline's index order.
        self.ahead = if race.direction == Direction::Cw {
            -6
        } else {
            6
        };
    }
    fn act(&mut self, obs: &Observation<'_>) -> Action {
        let car = &obs.state.expect("uses_state() is true").cars[obs.car];
        let k = obs.track.nearest_point(car.position);
        let q = obs.track.points[loop_index(k, self.ahead, obs.track.points.len())];
        let error = wrap_diff(car.angle, heading_to(car.position, [q.x, q.y]));
        let gas = if car.speed < 25.0 { 1.0 } else { 0.0 };
        Action::new((2.0 * error).clamp(-1.0, 1.0), gas, 0.0) // steer, gas, brake
    }
    fn uses_pixels(&self) -> bool {
        false // no agent of this race reads pixels, so the env skips rendering
    }
    fn uses_state(&self) -> bool {
        true
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The registry turns spec strings into fresh agents: the built-in kinds plus ours.
    let mut registry = Registry::builtin();
    registry.register(AgentKind {
        name: "mine".into(),
        usage: "mine".into(),
        about: "full throttle, proportional steering".into(),
        factory: Arc::new(|_spec| Ok(Box::new(MyAgent { ahead: 6 }))),
    });
    let names = ["mine", "racer"];
    let mut agents = Vec::new();
    for name in names {
        agents.push(registry.build(&AgentSpec::parse(name)?)?);
    }

    // One race, as the harness runs it (arena/src/race.rs): car i is agents[i].
    let n = agents.len();
    let mut env = MultiCarRacing::new(EnvConfig {
        num_agents: n,
        render_observations: agents.iter().any(|a| a.uses_pixels()),
        ..EnvConfig::default()
    })?;
    let mut pixels = env.reset(Some(0))?;
    let track = env.track().clone();
    let direction = env.state().direction;
    for (car, a) in agents.iter_mut().enumerate() {
        let info = RaceInfo {
            car,
            num_agents: n,
            track: &track,
            direction,
        };
        a.reset(car as u64, &info);
    }
    let mut prev_actions = vec![Action::default(); n];
    loop {
        let state = env.state();
        let mut actions = Vec::with_capacity(n);
        for (car, a) in agents.iter_mut().enumerate() {
            let obs = Observation {
                car,
                pixels: &pixels[car],
                state: a.uses_state().then_some(&state),
                track: &track,
                all_pixels: &pixels,
                prev_actions: &prev_actions,
            };
            actions.push(a.act(&obs));
        }
        let r = env.step(&actions)?;
        pixels = r.observations;
        prev_actions = actions;
        if r.terminated.iter().chain(&r.truncated).any(|&end| end) {
            for (car, name) in names.iter().enumerate() {
                println!(
                    "{name}: score {:.1}, {} of {} tiles",
                    r.info.returns[car],
                    r.info.tiles_visited[car],
                    track.n_tiles()
                );
            }
            println!("{} steps, track seed 0, {direction:?}", r.info.step);
            return Ok(());
        }
    }
}
