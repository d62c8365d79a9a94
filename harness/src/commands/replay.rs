//! `harness replay --run DIR --race N [--out FILE]`: the replay file of one race of a tournament or
//! single-agent run, rerun from the run's own seeds and agents and checked against its recorded
//! rows (docs/protocol.md#replays).

use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A tournament or single-agent run directory (its run.json).
    #[arg(long)]
    pub run: PathBuf,
    /// The race index (the `race` column of races.csv or scores.csv).
    #[arg(long)]
    pub race: usize,
    /// Where to write the replay (default DIR/replays/race-NNNNN.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let registry = arena::race::default_registry();
    let cfg = arena::run_dir::read_config(&a.run)?;
    let jobs = match cfg.kind {
        arena::run_dir::RunKind::Tournament => arena::tournament::jobs(&cfg),
        arena::run_dir::RunKind::Eval => arena::eval::jobs(&cfg),
    };
    let replay = arena::replay::of_run(&a.run, &cfg, &jobs, a.race, &registry)?;
    let out = a
        .out
        .unwrap_or_else(|| arena::replay::path_in(&a.run, a.race));
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    replay.write(&out)?;
    println!("{}", out.display());
    Ok(())
}
