//! One race between agents, its outcome (docs/protocol.md#outcome-of-a-race), and the top-down
//! picture of a race.

use anyhow::{Context, Result, bail};
use baselines::{Agent, AgentSpec, Observation, RaceInfo, Registry};
use env::{Direction, EnvConfig, MultiCarRacing, StartOrder};
use serde::{Deserialize, Serialize};

/// Two scores closer than this are tied (docs/protocol.md#outcome-of-a-race).
pub const TIE_EPS: f64 = 1e-9;

/// Track seed of track `t` under master seed `master` ([`foundation::seeds::track`]).
pub fn track_seed(master: u64, t: u64) -> u64 {
    foundation::seeds::track(master, t)
}

/// Reset seed of the agent in car `car` of race `race` of pairing `pairing`
/// ([`foundation::seeds::agent`]).
pub fn agent_seed(master: u64, pairing: u64, race: u64, car: u64) -> u64 {
    foundation::seeds::agent(master, pairing, race, car)
}

/// `--direction`: fixed, or drawn per reset by the env from the reset seed (the original default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum DirectionChoice {
    Ccw,
    Cw,
    Random,
}

/// `--start-order`, mirroring `env::StartOrder`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum StartChoice {
    Identity,
    Random,
}

/// The agent kinds the command line knows: the baselines crate's (`random`, `pure-pursuit`,
/// `racer`, `external:COMMAND`), `checkpoint:DIR[@N]|FILE`, a trained `individual`, `joint` or `dlc`
/// agent, and `baseline:METHOD[:sK]`, the committed ones.
pub fn default_registry() -> Registry {
    let mut r = Registry::builtin();
    r.register(dlc::checkpoint_agent::checkpoint_kind());
    r.register(dlc::checkpoint_agent::baseline_kind());
    r
}

/// Everything that fixes a race besides the agents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RaceSetup {
    pub track_seed: u64,
    pub direction: DirectionChoice,
    pub start_order: StartChoice,
    /// Reset seed of each car's agent.
    pub agent_seeds: Vec<u64>,
    /// gym TimeLimit (1000 in the original).
    pub max_steps: u32,
}

/// One car's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarResult {
    pub agent: String,
    /// The protocol's score: the sum of the step rewards (−100 included when it left the field).
    pub total_reward: f64,
    /// The env's running score (HUD value, no −100).
    pub env_score: f64,
    pub tiles: usize,
    pub left_playfield: bool,
    /// Visited every tile (which ends the race for everybody).
    pub finished: bool,
    pub start_slot: usize,
}

/// A race's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RaceResult {
    pub steps: u32,
    /// Car index of the winner (highest score); None for a draw (top scores within 1e-9).
    pub winner: Option<usize>,
    pub winner_agent: Option<String>,
    pub direction: Direction,
    pub n_tiles: usize,
    pub track_seed: u64,
    pub cars: Vec<CarResult>,
}

/// The winner (docs/protocol.md#outcome-of-a-race): the highest score; a draw if the best two are
/// within 1e-9.
pub fn winner(scores: &[f64]) -> Option<usize> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    match order.as_slice() {
        [] => None,
        [only] => Some(*only),
        [a, b, ..] if (scores[*a] - scores[*b]).abs() <= TIE_EPS => None,
        [a, ..] => Some(*a),
    }
}

/// Receives a frame after reset and after every step (for the GIF replay).
pub trait FrameSink {
    fn frame(&mut self, env: &MultiCarRacing) -> Result<()>;
}

impl RaceSetup {
    /// The env a race of `num_agents` cars runs in; `pixels` renders observations.
    fn env_config(&self, num_agents: usize, pixels: bool) -> EnvConfig {
        EnvConfig {
            num_agents,
            direction: match self.direction {
                DirectionChoice::Cw => Direction::Cw,
                _ => Direction::Ccw,
            },
            use_random_direction: self.direction == DirectionChoice::Random,
            start_order: match self.start_order {
                StartChoice::Identity => StartOrder::Identity,
                StartChoice::Random => StartOrder::Random,
            },
            max_episode_steps: self.max_steps,
            render_observations: pixels,
            ..EnvConfig::default()
        }
    }
}

/// The car whose action the env refused, if the error is about one.
fn refused_car(e: &env::EnvError) -> Option<usize> {
    match e {
        env::EnvError::ActionOutOfRange { car, .. }
        | env::EnvError::NonFiniteAction { car, .. } => Some(*car),
        _ => None,
    }
}

/// Runs one race: `agents[i]` drives car i. Builds fresh agents from `registry`.
pub fn run_race(
    registry: &Registry,
    agents: &[(String, AgentSpec)],
    setup: &RaceSetup,
    sink: Option<&mut dyn FrameSink>,
) -> Result<RaceResult> {
    if agents.is_empty() {
        bail!("a race needs at least one agent");
    }
    if setup.agent_seeds.len() != agents.len() {
        bail!(
            "{} agents but {} agent seeds",
            agents.len(),
            setup.agent_seeds.len()
        );
    }
    let mut built: Vec<Box<dyn Agent>> = agents
        .iter()
        .map(|(_, s)| registry.build(s))
        .collect::<Result<_, _>>()
        .map_err(anyhow::Error::from)?;
    let pixels = sink.is_some() || built.iter().any(|a| a.uses_pixels());
    let config = setup.env_config(agents.len(), pixels);
    let mut env = MultiCarRacing::new(config).context("creating the env")?;
    let mut obs = env
        .reset(Some(setup.track_seed))
        .context("resetting the env")?;
    let track = env.track().clone();
    let mut state = env.state();
    let direction = state.direction;
    let at = |i: usize, step: u32| {
        format!(
            "agent `{}` (car {i}) on track seed {}, step {step}",
            agents[i].0, setup.track_seed
        )
    };
    for (i, a) in built.iter_mut().enumerate() {
        let info = RaceInfo {
            car: i,
            num_agents: agents.len(),
            track: &track,
            direction,
        };
        a.try_reset(setup.agent_seeds[i], &info)
            .with_context(|| at(i, 0))?;
    }
    let uses_state: Vec<bool> = built.iter().map(|a| a.uses_state()).collect();
    let mut sink = sink;
    if let Some(s) = sink.as_deref_mut() {
        s.frame(&env)?;
    }
    let n = agents.len();
    let mut left = vec![false; n];
    let mut returns = vec![0.0; n];
    let mut env_score = vec![0.0; n];
    let mut tiles = vec![0usize; n];
    let mut steps = 0;
    let mut prev_actions = vec![env::Action::default(); n];
    loop {
        crate::interrupt::check()?;
        let actions: Vec<env::Action> = built
            .iter_mut()
            .enumerate()
            .map(|(i, a)| {
                a.try_act(&Observation {
                    car: i,
                    pixels: &obs[i],
                    state: if uses_state[i] { Some(&state) } else { None },
                    track: &track,
                    all_pixels: &obs,
                    prev_actions: &prev_actions,
                })
                .with_context(|| at(i, steps + 1))
            })
            .collect::<Result<_>>()?;
        // An action the env refuses is the agent's: the error names it, its car and the step.
        let r = env.step(&actions).map_err(|e| match refused_car(&e) {
            Some(c) => anyhow::Error::from(e).context(at(c, steps + 1)),
            None => anyhow::Error::from(e).context("stepping the env"),
        })?;
        prev_actions = actions;
        for i in 0..n {
            left[i] |= r.info.left_playfield[i];
        }
        returns.clone_from(&r.info.returns);
        env_score.clone_from(&r.info.total_rewards);
        tiles.clone_from(&r.info.tiles_visited);
        steps = r.info.step;
        obs = r.observations;
        if let Some(s) = sink.as_deref_mut() {
            s.frame(&env)?;
        }
        if r.terminated.iter().any(|&t| t) || r.truncated.iter().any(|&t| t) {
            break;
        }
        state = env.state();
    }
    let final_state = env.state();
    let w = winner(&returns);
    let cars = (0..n).map(|i| CarResult {
        agent: agents[i].0.clone(),
        total_reward: returns[i],
        env_score: env_score[i],
        tiles: tiles[i],
        left_playfield: left[i],
        finished: tiles[i] == track.n_tiles(),
        start_slot: final_state.cars[i].start_slot,
    });
    Ok(RaceResult {
        steps,
        winner: w,
        winner_agent: w.map(|i| agents[i].0.clone()),
        direction,
        n_tiles: track.n_tiles(),
        track_seed: setup.track_seed,
        cars: cars.collect(),
    })
}

/// Top-down picture cropped to the track (plus a 25 m margin) so the cars are visible; built from
/// the env's public scene types (hull pose and steering angles from the state; tread phase 0,
/// which only changes the wheel stripes).
pub fn topdown_of_track(env: &MultiCarRacing, size: usize) -> env::render::Canvas {
    use env::render::{CarDrawing, Scene, WheelPose};
    let st = env.state();
    let cars: Vec<CarDrawing> = st
        .cars
        .iter()
        .map(|c| {
            let poses: [WheelPose; 4] = std::array::from_fn(|w| {
                let v = env::car::WHEEL_POS[w];
                let r = env::car::rotate(c.angle, v);
                WheelPose {
                    position: [c.position[0] + r[0], c.position[1] + r[1]],
                    angle: c.angle + c.joint_angles[w],
                    phase: 0.0,
                }
            });
            CarDrawing::from_poses(c.position, c.angle, &poses)
        })
        .collect();
    let track = env.track();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &track.points {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let center = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]) + 50.0;
    let colors: Vec<[f64; 3]> = st.cars.iter().map(|c| c.color).collect();
    let scene = Scene {
        track,
        touched: env.touched_tiles(),
        cars: &cars,
    };
    let mut canvas = env::render::topdown::topdown_window(&scene, &colors, size, center, span);
    // A ring in each car's colour: at whole-track scale a car is only a few pixels long.
    let k = size as f64 / span;
    for c in &st.cars {
        let px = (c.position[0] - center[0] + span / 2.0) * k;
        let py = size as f64 - (c.position[1] - center[1] + span / 2.0) * k;
        let rgb = c.color.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
        ring(&mut canvas, px, py, 9.0, 2.0, rgb);
    }
    canvas
}

fn ring(canvas: &mut env::render::Canvas, cx: f64, cy: f64, r: f64, width: f64, rgb: [u8; 3]) {
    let (w, h) = (canvas.width as i64, canvas.height as i64);
    let reach = (r + width).ceil() as i64;
    for y in (cy as i64 - reach)..=(cy as i64 + reach) {
        for x in (cx as i64 - reach)..=(cx as i64 + reach) {
            if x < 0 || y < 0 || x >= w || y >= h {
                continue;
            }
            let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
            if (d - r).abs() <= width / 2.0 {
                let i = ((y * w + x) * 3) as usize;
                canvas.data[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winner_rule() {
        assert_eq!(winner(&[1.0, 2.0]), Some(1));
        assert_eq!(winner(&[5.0, 5.0 + 1e-10]), None);
        assert_eq!(winner(&[5.0, 5.0 + 1e-6]), Some(1));
        assert_eq!(winner(&[3.0]), Some(0));
        assert_eq!(winner(&[1.0, 9.0, 9.0]), None);
        assert_eq!(winner(&[9.0, 1.0, 8.0]), Some(0));
    }
}
