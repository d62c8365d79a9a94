//! `harness stats`: rliable-style aggregates of any score CSV (docs/statistics.md), computed by
//! `score_stats`.

use anyhow::Result;
use clap::Args as ClapArgs;
use experiments::score_stats::{Query, compute};
use experiments::stats;
use experiments::table::Table;
use std::path::PathBuf;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The score CSV (a header row, then one row per score).
    #[arg(long)]
    pub input: PathBuf,
    /// Column holding the score.
    #[arg(long)]
    pub score: String,
    /// Column naming the method / group.
    #[arg(long)]
    pub group: String,
    /// Column naming the run (seed) within a group.
    #[arg(long)]
    pub run: String,
    /// Column naming the task (default: one task).
    #[arg(long)]
    pub task: Option<String>,
    /// Bootstrap replicates per confidence interval.
    #[arg(long, default_value_t = stats::DEFAULT_REPS)]
    pub reps: usize,
    /// Seed of the bootstrap resampler (the output is a function of the CSV and this seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print JSON (otherwise a table).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let t = Table::read(&a.input)?;
    let v = compute(
        &t,
        &Query {
            score: a.score,
            group: a.group,
            run: a.run,
            task: a.task,
            reps: a.reps,
            seed: a.seed,
        },
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{:<30} {:>26} {:>26} {:>26}",
            "group", "IQM [95% CI]", "mean [95% CI]", "median of means [95% CI]"
        );
        for (g, o) in v["groups"].as_object().unwrap() {
            let cell = |k: &str| {
                let e = &o[k];
                format!(
                    "{:.4} [{:.4}, {:.4}]",
                    e["point"].as_f64().unwrap(),
                    e["ci"][0].as_f64().unwrap(),
                    e["ci"][1].as_f64().unwrap()
                )
            };
            println!(
                "{:<30} {:>26} {:>26} {:>26}",
                g,
                cell("iqm"),
                cell("mean"),
                cell("median_of_means")
            );
        }
        for (p, e) in v["probability_of_improvement"].as_object().unwrap() {
            println!(
                "P({p}) = {:.4} [{:.4}, {:.4}]",
                e["point"].as_f64().unwrap(),
                e["ci"][0].as_f64().unwrap(),
                e["ci"][1].as_f64().unwrap()
            );
        }
    }
    Ok(())
}
