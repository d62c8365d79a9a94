//! `harness tournament`: a round-robin tournament into a run directory
//! (docs/protocol.md#the-round-robin).

use crate::commands::{RunArgs, with_threads};
use anyhow::Result;
use arena::race::{self, StartChoice};
use arena::run_dir::RunConfig;
use arena::tournament;
use clap::Args as ClapArgs;
use experiments::report;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Comma-separated agents, each SPEC or LABEL@SPEC, e.g. `random,pure-pursuit,racer`.
    #[arg(long)]
    pub agents: String,
    /// Races per pairing: even, each track raced twice with the start slots swapped.
    #[arg(long)]
    pub races_per_pairing: usize,
    /// Master seed: the track seeds (the same tracks for every pairing) and the agents' reset seeds
    /// derive from it.
    #[arg(long)]
    pub seed: u64,
    /// Run directory (created; an existing one must hold the same run, which then resumes).
    #[arg(long)]
    pub out: PathBuf,
    /// Start grid: identity (car 0, the first agent of the pairing or, in the swapped race, the
    /// second, takes grid slot 0) or random (the env shuffles the slots from the track's seed).
    #[arg(long, value_enum, default_value_t = StartChoice::Identity)]
    pub start_order: StartChoice,
    #[command(flatten)]
    pub run: RunArgs,
}

pub fn run(a: Args) -> Result<()> {
    let registry = race::default_registry();
    let mut cfg = RunConfig::tournament(
        baselines::parse_labeled_list(&a.agents)?,
        a.races_per_pairing,
        a.seed,
    );
    a.run.apply(&mut cfg);
    cfg.start_order = a.start_order;
    let out = with_threads(a.run.threads, || {
        tournament::run(&cfg, &a.out, &registry, true)
    })??;
    report::rebuild_run(&a.out)?;
    let s = report::summarize_tournament(&a.out)?;
    println!(
        "{:<44} {:>6} {:>5} {:>5} {:>9} {:>10} {:>8}",
        "agent", "races", "wins", "draws", "win_ratio", "mean_score", "rating"
    );
    for (i, ag) in s.agents.iter().enumerate() {
        println!(
            "{:<44} {:>6} {:>5} {:>5} {:>9.3} {:>10.1} {:>8.0}",
            ag.agent, ag.races, ag.wins, ag.draws, ag.win_ratio, ag.mean_score, s.ratings[i].point
        );
    }
    println!(
        "{} races ({} run now) in {:.1} s on {} threads: {:.2} races/s; results in {}",
        out.races_total,
        out.races_run,
        out.seconds,
        a.run.threads.unwrap_or_else(rayon::current_num_threads),
        out.races_per_second(),
        a.out.display()
    );
    Ok(())
}
