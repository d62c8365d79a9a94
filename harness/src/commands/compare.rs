//! `harness compare`: your agents against the committed DLC baselines (docs/protocol.md#harness-compare).

use crate::commands::with_threads;
use anyhow::{Context, Result};
use arena::race;
use clap::Args as ClapArgs;
use experiments::compare::{self, CompareConfig};
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// An agent to compare, SPEC or LABEL@SPEC (repeatable), e.g. `racer` or
    /// `"mine@external:python3 scripts/external_agent.py"`.
    #[arg(long = "agent", required_unless_present = "run")]
    pub agents: Vec<String>,
    /// The committed baseline set (results/reference/SET/agents/): quick (race 60, seeds 0-2) or
    /// long (race 500, seeds 0-4).
    #[arg(long, default_value = dlc::baseline_set::DEFAULT_BASELINES, conflicts_with = "run",
          value_parser = clap::builder::PossibleValuesParser::new(dlc::baseline_set::BASELINE_SETS.iter().map(|s| s.name)))]
    pub baselines: String,
    /// Race the methods' checkpoints of a finished `harness reproduce` DIR (with --stage) instead
    /// of the committed baselines.
    #[arg(long, value_name = "DIR", requires = "stage")]
    pub run: Option<PathBuf>,
    /// With --run: the stage (training races) whose checkpoints race, e.g. 60.
    #[arg(long, requires = "run")]
    pub stage: Option<usize>,
    /// Leave out the fixed references `racer` and `random`.
    #[arg(long)]
    pub no_references: bool,
    /// Seeds, comma-separated: one round robin each (default: every seed of the set; with --run, every seed of the
    /// run).
    #[arg(long)]
    pub seeds: Option<String>,
    /// Races per pairing (even: each track raced twice with the start slots swapped).
    #[arg(long, default_value_t = 100)]
    pub races_per_pairing: usize,
    /// Env steps per race (the protocol's 1000).
    #[arg(long, default_value_t = 1000)]
    pub max_steps: u32,
    /// Output directory: DIR/sK/ per seed, DIR/leaderboard.csv, DIR/leaderboard.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

pub fn run(a: Args) -> Result<()> {
    let run = match (&a.run, a.stage) {
        (Some(dir), Some(stage)) => Some(compare::run_stage(dir, stage)?),
        _ => None,
    };
    let seeds = match (&a.seeds, &run) {
        (Some(list), _) => list
            .split(',')
            .map(|s| {
                s.trim().parse::<usize>().with_context(|| {
                    format!("--seeds {list:?}: comma-separated seed indices, e.g. 0,1,2")
                })
            })
            .collect::<Result<Vec<_>>>()?,
        (None, Some(r)) => (0..r.seeds).collect(),
        (None, None) => compare::default_seeds(&a.baselines)?,
    };
    let agents = a
        .agents
        .iter()
        .map(|s| baselines::LabeledSpec::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    let cfg = CompareConfig {
        agents,
        baselines: a.baselines.clone(),
        seeds,
        races_per_pairing: a.races_per_pairing,
        max_steps: a.max_steps,
        run,
        references: !a.no_references,
    };
    let registry = race::default_registry();
    let t0 = std::time::Instant::now();
    let lb = with_threads(a.threads, || compare::run(&cfg, &a.out, &registry, true))??;
    println!(
        "{:<4} {:<28} {:>6} {:>20} {:>24} {:>20}",
        "rank", "agent", "races", "win ratio [95% CI]", "mean score [95% CI]", "Elo [95% CI]"
    );
    for (r, s) in lb.standings.iter().enumerate() {
        println!(
            "{:<4} {:<28} {:>6} {:>20} {:>24} {:>20}",
            r + 1,
            experiments::figures::short_label(&s.agent, 28),
            s.races,
            format!(
                "{:.2} [{:.2}, {:.2}]",
                s.win_ratio.point, s.win_ratio.ci[0], s.win_ratio.ci[1]
            ),
            format!(
                "{:.1} [{:.1}, {:.1}]",
                s.mean_score.point, s.mean_score.ci[0], s.mean_score.ci[1]
            ),
            format!(
                "{:.0} [{:.0}, {:.0}]",
                s.elo.point, s.elo.ci[0], s.elo.ci[1]
            ),
        );
    }
    for c in &lb.cycles() {
        println!("not transitive (a single rating hides this cycle): {c}");
    }
    println!(
        "{:.1} s; {}, {} and leaderboard.png in {}",
        t0.elapsed().as_secs_f64(),
        compare::LEADERBOARD_CSV,
        compare::IMPROVEMENT_CSV,
        a.out.display()
    );
    println!("results page: {}", a.out.join("index.html").display());
    Ok(())
}
