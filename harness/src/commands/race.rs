//! `harness race`: one race, printed as JSON, optionally replayed as a GIF.

use anyhow::{Result, ensure};
use arena::race::{self, DirectionChoice, RaceSetup, StartChoice};
use arena::replay::{Both, ReplayRecorder};
use clap::Args as ClapArgs;
use experiments::gif::GifRecorder;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Track seed (gym-0.17 seeding; also seeds the env's direction/start draws).
    #[arg(long)]
    pub track_seed: u64,
    /// Comma-separated agents, one per car, each SPEC or LABEL@SPEC, e.g. `racer,mine@pure-pursuit:k=6,gain=2`.
    #[arg(long)]
    pub agents: String,
    /// Driving direction: ccw, cw, or random (drawn by the env from --track-seed, the original's
    /// default).
    #[arg(long, value_enum, default_value_t = DirectionChoice::Random)]
    pub direction: DirectionChoice,
    /// Start grid: random (the env shuffles the slots from --track-seed, the original's behaviour)
    /// or identity (car i in grid slot i).
    #[arg(long, value_enum, default_value_t = StartChoice::Random)]
    pub start_order: StartChoice,
    /// Master seed of the agents' own randomness (agent seed of car c = agent_seed(seed, 0, 0, c)).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// gym TimeLimit.
    #[arg(long, default_value_t = 1000)]
    pub max_steps: u32,
    /// Print the result as JSON (the only output format; kept for the documented command form).
    #[arg(long)]
    pub json: bool,
    /// Write an animated replay: top-down view beside each car's 96x96 view.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Keep every n-th step in the GIF (5: 10 frames per second of race, under 2 MB for 1000 steps).
    #[arg(long, default_value_t = 5)]
    pub gif_every: usize,
    /// Write the race's replay file (JSON: the track, then each car's pose and score per step;
    /// docs/protocol.md#replays).
    #[arg(long)]
    pub replay: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let registry = race::default_registry();
    let entries = baselines::parse_labeled_list(&a.agents)?;
    for e in &entries {
        registry.check_spec(&e.spec)?;
    }
    ensure!(
        a.max_steps > 0,
        "--max-steps must be at least 1 (default 1000)"
    );
    let agents: Vec<(String, baselines::AgentSpec)> =
        entries.into_iter().map(|e| (e.label, e.spec)).collect();
    let setup = RaceSetup {
        track_seed: a.track_seed,
        direction: a.direction,
        start_order: a.start_order,
        agent_seeds: (0..agents.len())
            .map(|c| race::agent_seed(a.seed, 0, 0, c as u64))
            .collect(),
        max_steps: a.max_steps,
    };
    let labels: Vec<String> = agents.iter().map(|(l, _)| l.clone()).collect();
    let mut gif = a
        .gif
        .as_ref()
        .map(|_| GifRecorder::new(a.gif_every, labels.clone()));
    let mut replay = a.replay.as_ref().map(|_| ReplayRecorder::new(labels));
    let mut both;
    let sink: Option<&mut dyn race::FrameSink> = match (gif.as_mut(), replay.as_mut()) {
        (Some(g), Some(r)) => {
            both = Both(g, r);
            Some(&mut both)
        }
        (Some(g), None) => Some(g),
        (None, Some(r)) => Some(r),
        (None, None) => None,
    };
    let result = race::run_race(&registry, &agents, &setup, sink)?;
    if let (Some(r), Some(p)) = (&gif, &a.gif) {
        r.write(p)?;
        eprintln!("wrote {}", p.display());
    }
    if let (Some(r), Some(p)) = (replay, &a.replay) {
        r.finish(&result)?.write(p)?;
        eprintln!("wrote {}", p.display());
    }
    println!("{}", serde_json::to_string_pretty(&result)?);
    Ok(())
}
