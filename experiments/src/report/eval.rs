//! A single-agent evaluation run's summary (`eval_summary.csv`).

use super::{SUMMARY_REPS, six, write_rows};
use crate::stats::{self, Estimate, Scores};
use anyhow::{Result, ensure};
use arena::run_dir::{self, RunConfig, RunKind, SCORES_CSV, ScoreRow};
use foundation::seeds;
use serde::Serialize;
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
    let row = EvalSummaryRow {
        agent: &s.agent,
        races: s.races,
        mean: s.mean.point,
        mean_ci_low: s.mean.ci[0],
        mean_ci_high: s.mean.ci[1],
        iqm: s.iqm.point,
        iqm_ci_low: s.iqm.ci[0],
        iqm_ci_high: s.iqm.ci[1],
        median_of_means: s.median_of_means.point,
        median_of_means_ci_low: s.median_of_means.ci[0],
        median_of_means_ci_high: s.median_of_means.ci[1],
        median_race: s.median_race,
        finished: s.finished,
        left_playfield: s.left_playfield,
    };
    Ok(vec![write_rows(&dir.join("eval_summary.csv"), &[row])?])
}

/// The line of `eval_summary.csv`: each estimate with its 95 % bootstrap CI.
#[derive(Serialize)]
struct EvalSummaryRow<'a> {
    agent: &'a str,
    races: usize,
    #[serde(serialize_with = "six")]
    mean: f64,
    #[serde(serialize_with = "six")]
    mean_ci_low: f64,
    #[serde(serialize_with = "six")]
    mean_ci_high: f64,
    #[serde(serialize_with = "six")]
    iqm: f64,
    #[serde(serialize_with = "six")]
    iqm_ci_low: f64,
    #[serde(serialize_with = "six")]
    iqm_ci_high: f64,
    #[serde(serialize_with = "six")]
    median_of_means: f64,
    #[serde(serialize_with = "six")]
    median_of_means_ci_low: f64,
    #[serde(serialize_with = "six")]
    median_of_means_ci_high: f64,
    #[serde(serialize_with = "six")]
    median_race: f64,
    finished: usize,
    left_playfield: usize,
}
