//! A single-agent evaluation run's summary (`eval_summary.csv`).

use super::{SUMMARY_REPS, f, write_csv};
use crate::stats::{self, Estimate, Scores};
use anyhow::{Result, ensure};
use arena::run_dir::{self, RunConfig, RunKind, SCORES_CSV, ScoreRow};
use arena::seeds;
use std::path::{Path, PathBuf};

/// One eval's summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EvalSummary {
    pub agent: String,
    pub races: usize,
    pub mean: Estimate,
    pub iqm: Estimate,
    /// rliable's median: over tasks of each task's mean over runs. An eval is one task, so this
    /// is the mean; `median_race` is the median race score.
    pub median_of_means: Estimate,
    pub median_race: f64,
    pub finished: usize,
    pub left_playfield: usize,
}

pub fn summarize_eval(dir: &Path) -> Result<(RunConfig, EvalSummary, Vec<f64>)> {
    let config = run_dir::read_config(dir)?;
    ensure!(
        config.kind == RunKind::Eval,
        "{} is not an eval run",
        dir.display()
    );
    let path = dir.join(SCORES_CSV);
    let rows: Vec<ScoreRow> = run_dir::read_rows(&path)?;
    let scores: Vec<f64> = rows.iter().map(|r| r.score).collect();
    ensure!(
        scores.len() == config.races,
        "{} holds {} of {} races: finish the run first (rerun the same command to resume)",
        path.display(),
        scores.len(),
        config.races
    );
    // The races are the runs of one task, so the bootstrap resamples races.
    let m = Scores::single_task(scores.clone())?;
    let est =
        stats::aggregate_estimates(&m, SUMMARY_REPS, seeds::eval_summary_bootstrap(config.seed))?;
    let summary = EvalSummary {
        agent: config.agents[0].label.clone(),
        races: scores.len(),
        iqm: est[0].1,
        mean: est[1].1,
        median_of_means: est[2].1,
        median_race: stats::median(&scores),
        finished: rows.iter().filter(|r| r.finished).count(),
        left_playfield: rows.iter().filter(|r| r.left_playfield).count(),
    };
    Ok((config, summary, scores))
}

pub(super) fn write_eval(dir: &Path, s: &EvalSummary) -> Result<Vec<PathBuf>> {
    let header: Vec<String> = [
        "agent",
        "races",
        "mean",
        "mean_ci_low",
        "mean_ci_high",
        "iqm",
        "iqm_ci_low",
        "iqm_ci_high",
        "median_of_means",
        "median_of_means_ci_low",
        "median_of_means_ci_high",
        "median_race",
        "finished",
        "left_playfield",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let e = |x: &Estimate| [f(x.point), f(x.ci[0]), f(x.ci[1])];
    let mut row = vec![s.agent.clone(), s.races.to_string()];
    row.extend(e(&s.mean));
    row.extend(e(&s.iqm));
    row.extend(e(&s.median_of_means));
    row.push(f(s.median_race));
    row.push(s.finished.to_string());
    row.push(s.left_playfield.to_string());
    let p = dir.join("eval_summary.csv");
    write_csv(&p, &header, &[row])?;
    Ok(vec![p])
}
