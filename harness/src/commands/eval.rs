//! `harness eval`: single-agent evaluation into a run directory
//! (docs/protocol.md#single-agent-evaluations).

use crate::commands::{RunArgs, with_threads};
use anyhow::Result;
use arena::race;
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
    #[command(flatten)]
    pub run: RunArgs,
}

pub fn run(a: Args) -> Result<()> {
    let registry = race::default_registry();
    let mut cfg = arena::eval::config(&a.agent, a.races, a.seed)?;
    a.run.apply(&mut cfg);
    let out = with_threads(a.run.threads, || {
        arena::eval::run(&cfg, &a.out, &registry, true)
    })??;
    experiments::report::rebuild_run(&a.out)?;
    let (_, s, _) = experiments::report::summarize_eval(&a.out)?;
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
