//! `harness eval`: single-agent evaluation into a run directory
//! (docs/protocol.md#single-agent-evaluations).

use crate::commands::{parse_meta, with_threads};
use crate::race::{self, DirectionChoice};
use anyhow::Result;
use clap::Args as ClapArgs;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// One agent: SPEC or LABEL@SPEC, e.g. `racer` or `dlc@checkpoint:PATH`.
    #[arg(long)]
    pub agent: String,
    /// Races, one per track: race r is on track r of --seed, which a tournament with the same
    /// --seed races in races 2r and 2r + 1 of every pairing.
    #[arg(long)]
    pub races: usize,
    /// Master seed: the track seeds and the agent's reset seeds derive from it.
    #[arg(long)]
    pub seed: u64,
    /// Run directory (created; an existing one must hold the same run, which then resumes).
    #[arg(long)]
    pub out: PathBuf,
    /// Driving direction: ccw, cw, or random (drawn by the env from each track's seed, the
    /// original's default).
    #[arg(long, value_enum, default_value_t = DirectionChoice::Random)]
    pub direction: DirectionChoice,
    /// Env steps per race (gym's TimeLimit; the original's is 1000).
    #[arg(long, default_value_t = 1000)]
    pub max_steps: u32,
    /// Labels recorded in run.json and used by reports, `key=value` (repeatable), e.g. stage=50.
    #[arg(long = "meta", value_parser = parse_meta)]
    pub meta: Vec<(String, String)>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

pub fn run(a: Args) -> Result<()> {
    let registry = race::default_registry();
    let mut cfg = crate::eval::config(&a.agent, a.races, a.seed)?;
    cfg.direction = a.direction;
    cfg.max_steps = a.max_steps;
    cfg.meta = a.meta.into_iter().collect();
    let out = with_threads(a.threads, || {
        crate::eval::run(&cfg, &a.out, &registry, true)
    })??;
    crate::report::rebuild_run(&a.out)?;
    let (_, s, _) = crate::report::summarize_eval(&a.out)?;
    println!(
        "{}: {} races, mean score {:.1} [{:.1}, {:.1}], IQM {:.1} [{:.1}, {:.1}], finished {}/{}, left playfield {}",
        s.agent,
        s.races,
        s.mean.point,
        s.mean.ci[0],
        s.mean.ci[1],
        s.iqm.point,
        s.iqm.ci[0],
        s.iqm.ci[1],
        s.finished,
        s.races,
        s.left_playfield
    );
    println!(
        "{:.2} races/s ({} run now); results in {}",
        out.races_per_second(),
        out.races_run,
        a.out.display()
    );
    Ok(())
}
