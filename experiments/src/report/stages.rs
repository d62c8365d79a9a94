//! The stage grid of a tree of runs: reproduce's tournaments and single-agent evaluations by
//! (method, stage, seed), the references' levels, the units missing, and panels A–D drawn from them
//! (docs/protocol.md#figures).

use super::REFERENCES;
use super::ReportOutcome;
use super::eval::{summarize_eval, write_eval};
use super::tournament::{TournamentSummary, summarize_tournament, write_tournament};
use super::{SUMMARY_REPS, six, write_rows};
use crate::figures::{self, StagePanel};
use anyhow::Result;
use arena::run_dir::{self, RunConfig, RunKind};
use foundation::seeds;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// (unit kind, replicate, stage, agent for single-agent units) → completed.
pub(super) type UnitMap = BTreeMap<(&'static str, String, u64, String), bool>;

/// What the runs of a stage layout (meta `stage` and `replicate`) contribute to the panels.
#[derive(Default)]
pub(super) struct StageGrid {
    /// (panel, method) → stage → replicate → value.
    pub(super) cells: PanelCells,
    /// Every checkpoint's rating within its own tournament (checkpoints of different replicates
    /// or stages never meet, so there is no common scale across tournaments to fit jointly).
    pub(super) checkpoint_ratings: Vec<CheckpointRatingRow>,
    pub(super) units: UnitMap,
    pub(super) preset: Option<String>,
    /// The dashed levels of the references in panels A–D.
    pub(super) levels: PanelLevels,
}

/// (panel, agent) → stage → replicate → value.
pub(super) type ByPanel<S> = BTreeMap<(char, String), BTreeMap<S, BTreeMap<String, f64>>>;
/// The references' levels; the stage is none for a level that holds at every stage.
pub(super) type PanelLevels = ByPanel<Option<u64>>;

/// Rebuilds every run's own summaries (into `out`) and collects the stage grid from them; a run
/// that fails to summarise is reported in `out.missing`.
pub(super) fn stage_grid(
    dir: &Path,
    runs: &[PathBuf],
    out: &mut ReportOutcome,
) -> Result<StageGrid> {
    let mut grid = StageGrid::default();
    for run in runs {
        let cfg = run_dir::read_config(run)?;
        let stage = cfg.meta.get("stage").and_then(|s| s.parse::<u64>().ok());
        let rep = cfg.meta.get("replicate").cloned();
        let is_reference = cfg.meta.contains_key("reference");
        let (kind_name, who) = match cfg.kind {
            RunKind::Tournament if is_reference => ("references", String::new()),
            RunKind::Tournament => ("tournament", String::new()),
            RunKind::Eval => ("single", cfg.agents[0].label.clone()),
        };
        let key = (
            kind_name,
            rep.clone().unwrap_or_default(),
            stage.unwrap_or(0),
            who,
        );
        foundation::files::remove_dead_temp_files(run)?;
        let result = match cfg.kind {
            RunKind::Tournament => summarize_tournament(run).and_then(|s| {
                out.files.extend(write_tournament(run, &s)?);
                Ok(Some(s))
            }),
            RunKind::Eval => summarize_eval(run).and_then(|(_, s, _)| {
                out.files.extend(write_eval(run, &s)?);
                if let (Some(st), Some(r)) = (stage, &rep) {
                    put(&mut grid.cells, 'D', &s.agent, st, r, s.mean.point);
                } else if let (Some(r), true) = (&rep, is_reference) {
                    put(&mut grid.levels, 'D', &s.agent, None, r, s.mean.point);
                }
                Ok(None)
            }),
        };
        let summary = match result {
            Ok(s) => {
                out.runs.push(run.clone());
                if stage.is_some() && rep.is_some() {
                    grid.units.entry(key).or_insert(true);
                }
                s
            }
            Err(e) => {
                if stage.is_some() && rep.is_some() {
                    grid.units.insert(key, false);
                }
                out.missing.push(format!("{}: {e:#}", run.display()));
                continue;
            }
        };
        if grid.preset.is_none() && stage.is_some() {
            grid.preset = cfg.meta.get("preset").cloned();
        }
        if let (Some(s), Some(st), Some(r)) = (&summary, stage, &rep) {
            if is_reference {
                add_stage_levels(&mut grid.levels, &cfg, s, st, r);
            } else {
                // Relative to the report root, so the same experiment reports the same bytes
                // anywhere.
                let rel = run.strip_prefix(dir).unwrap_or(run).display().to_string();
                add_tournament(&mut grid, &cfg, s, st, r, &rel);
            }
        } else if let (Some(s), Some(r), true) = (&summary, &rep, is_reference) {
            for a in &s.agents {
                put(&mut grid.levels, 'C', &a.agent, None, r, a.mean_score);
            }
        }
    }
    Ok(grid)
}

/// The references raced against a stage's checkpoints (a tournament with a field): each
/// reference's win ratio against the methods is its panel A level at that stage, its win ratio
/// against the baseline its panel B level.
pub(super) fn add_stage_levels(
    levels: &mut PanelLevels,
    cfg: &RunConfig,
    s: &TournamentSummary,
    stage: u64,
    rep: &str,
) {
    let field = cfg.field.unwrap_or(0);
    let b = baseline_index(cfg, s);
    for (i, a) in s.agents.iter().enumerate().skip(field) {
        put(levels, 'A', &a.agent, Some(stage), rep, a.win_ratio);
        if let Some(w) = s.win_ratio(i, b) {
            put(levels, 'B', &a.agent, Some(stage), rep, w);
        }
    }
}

/// The agent that panel B compares the others with: the run's `baseline` meta value (default
/// `individual`, else the first agent).
pub(super) fn baseline_index(cfg: &RunConfig, s: &TournamentSummary) -> usize {
    cfg.meta
        .get("baseline")
        .and_then(|b| s.labels.iter().position(|l| l == b))
        .or_else(|| s.labels.iter().position(|l| l == "individual"))
        .unwrap_or(0)
}

/// Files `value` under (panel, agent) → stage → replicate, for panel cells (the stage a number)
/// and for reference levels (the stage optional) alike.
pub(super) fn put<S: Ord>(
    map: &mut ByPanel<S>,
    panel: char,
    agent: &str,
    stage: S,
    rep: &str,
    value: f64,
) {
    map.entry((panel, agent.to_string()))
        .or_default()
        .entry(stage)
        .or_default()
        .insert(rep.to_string(), value);
}

/// A stage tournament's panels A–C cells and its checkpoints' ratings. B compares every method
/// with the run's `baseline` meta value (default `individual`, else the first agent).
pub(super) fn add_tournament(
    grid: &mut StageGrid,
    cfg: &RunConfig,
    s: &TournamentSummary,
    stage: u64,
    rep: &str,
    run: &str,
) {
    let b = baseline_index(cfg, s);
    for (i, a) in s.agents.iter().enumerate() {
        grid.checkpoint_ratings.push(CheckpointRatingRow {
            replicate: rep.to_string(),
            stage,
            method: a.agent.clone(),
            rating: s.ratings[i].point,
            ci_low: s.ratings[i].ci[0],
            ci_high: s.ratings[i].ci[1],
            win_ratio: a.win_ratio,
            run: run.to_string(),
        });
        put(&mut grid.cells, 'A', &a.agent, stage, rep, a.win_ratio);
        put(&mut grid.cells, 'C', &a.agent, stage, rep, a.mean_score);
        if let Some(w) = (i != b).then(|| s.win_ratio(i, b)).flatten() {
            put(&mut grid.cells, 'B', &a.agent, stage, rep, w);
        }
    }
}

/// Units missing from the stage grid: every replicate × stage (× agent, for single-agent units)
/// seen anywhere should exist.
pub(super) fn missing_units(units: &UnitMap) -> Vec<String> {
    let reps: BTreeSet<&String> = units.keys().map(|k| &k.1).collect();
    let stages: BTreeSet<u64> = units.keys().map(|k| k.2).collect();
    let mut missing = Vec::new();
    for kind in ["tournament", "single", "references"] {
        let whos: BTreeSet<&String> = units.keys().filter(|k| k.0 == kind).map(|k| &k.3).collect();
        for r in &reps {
            for &s in &stages {
                for w in &whos {
                    if !units.contains_key(&(kind, (*r).clone(), s, (*w).clone())) {
                        let who = if w.is_empty() {
                            String::new()
                        } else {
                            format!(" agent {w}")
                        };
                        missing.push(format!(
                            "{kind} replicate {r} stage {s}{who}: no run directory"
                        ));
                    }
                }
            }
        }
    }
    missing
}

/// A line of `checkpoint_ratings.csv`: one checkpoint's rating in its stage tournament.
#[derive(serde::Serialize)]
pub(super) struct CheckpointRatingRow {
    replicate: String,
    stage: u64,
    method: String,
    #[serde(serialize_with = "six")]
    rating: f64,
    #[serde(serialize_with = "six")]
    ci_low: f64,
    #[serde(serialize_with = "six")]
    ci_high: f64,
    #[serde(serialize_with = "six")]
    win_ratio: f64,
    run: String,
}

/// A line of `reference_levels.csv`: a reference's level in a panel at a stage (none: every stage).
#[derive(serde::Serialize)]
struct ReferenceLevelRow {
    panel: String,
    agent: String,
    stage: Option<u64>,
    seeds: usize,
    #[serde(serialize_with = "six")]
    mean: f64,
}

pub(super) type PanelCells = ByPanel<u64>;

/// The four panels from per-(method, stage, replicate) values.
pub fn stage_panels(cells: &PanelCells, order: &[String]) -> Vec<StagePanel> {
    let spec = [
        (
            'A',
            "round-robin win ratio",
            "win ratio (draws ½)",
            Some((0.0, 1.0)),
            Some(0.5),
        ),
        (
            'B',
            "win ratio against individual",
            "win ratio vs individual",
            Some((0.0, 1.0)),
            Some(0.5),
        ),
        ('C', "tournament score", "mean race score", None, None),
        (
            'D',
            "single-agent score",
            "race score, alone on the track",
            None,
            None,
        ),
    ];
    spec.iter()
        .filter_map(|&(tag, title, y, yr, reference)| {
            let series: Vec<(String, BTreeMap<u64, Vec<f64>>)> = order
                .iter()
                .filter_map(|m| {
                    cells.get(&(tag, m.clone())).map(|st| {
                        (
                            m.clone(),
                            st.iter()
                                .map(|(&s, reps)| (s, reps.values().copied().collect()))
                                .collect(),
                        )
                    })
                })
                .collect();
            (!series.is_empty()).then(|| StagePanel {
                tag: tag.to_string(),
                title: title.into(),
                y_label: y.into(),
                x_label: "training races".into(),
                y_range: yr,
                reference,
                levels: Vec::new(),
                series,
                palette: order.to_vec(),
            })
        })
        .collect()
}

/// Each panel's reference levels, in `REFERENCES` order: the agent, its level, and one row per
/// stage (none for a flat level) of (stage, replicates, mean over them).
pub(super) fn panel_levels(
    levels: &PanelLevels,
    tag: char,
) -> Vec<(String, figures::Level, Vec<LevelRow>)> {
    REFERENCES
        .iter()
        .filter_map(|r| {
            let by_stage = levels.get(&(tag, r.to_string()))?;
            let rows: Vec<LevelRow> = by_stage
                .iter()
                .map(|(&stage, reps)| {
                    let mean = reps.values().sum::<f64>() / reps.len() as f64;
                    (stage, reps.len(), mean)
                })
                .collect();
            let level = match rows.as_slice() {
                [(None, _, mean)] => figures::Level::Flat(*mean),
                _ => figures::Level::PerStage(
                    rows.iter()
                        .filter_map(|&(st, _, mean)| Some((st?, mean)))
                        .collect(),
                ),
            };
            Some((r.to_string(), level, rows))
        })
        .collect()
}

/// One row of `reference_levels.csv`: the stage (none: every stage), the replicates, the mean.
pub(super) type LevelRow = (Option<u64>, usize, f64);

pub(super) fn write_panels(
    dir: &Path,
    cells: &PanelCells,
    levels: &PanelLevels,
    order: &[String],
    preset: &str,
) -> Result<Vec<PathBuf>> {
    let mut panels = stage_panels(cells, order);
    let mut level_rows = Vec::new();
    for p in &mut panels {
        let tag = p.tag.chars().next().expect("a panel has a tag");
        for (agent, level, rows) in panel_levels(levels, tag) {
            for (stage, reps, mean) in rows {
                level_rows.push(ReferenceLevelRow {
                    panel: p.tag.clone(),
                    agent: agent.clone(),
                    stage,
                    seeds: reps,
                    mean,
                });
            }
            p.levels.push((agent, level));
        }
    }
    let mut files = Vec::new();
    let mut sums = Vec::new();
    let mut rows = Vec::new();
    for (pi, p) in panels.iter().enumerate() {
        let s = figures::summarize(p, SUMMARY_REPS, seeds::stage_panel_bootstrap(pi as u64))?;
        for r in &s {
            rows.push(StageSummaryRow {
                panel: p.tag.clone(),
                method: r.method.clone(),
                stage: r.stage,
                seeds: r.seeds,
                mean: r.mean.point,
                mean_ci_low: r.mean.ci[0],
                mean_ci_high: r.mean.ci[1],
                iqm: r.iqm.point,
                iqm_ci_low: r.iqm.ci[0],
                iqm_ci_high: r.iqm.ci[1],
            });
        }
        files.extend(figures::save(
            &figures::StageFigure {
                panel: p,
                summary: &s,
                preset,
            },
            &dir.join(format!("panel_{}", p.tag)),
        )?);
        sums.push(s);
    }
    let p = write_rows(&dir.join("stage_summary.csv"), &rows)?;
    files.push(p);
    if !level_rows.is_empty() {
        files.push(write_rows(&dir.join("reference_levels.csv"), &level_rows)?);
    }
    let combined = figures::CombinedFigure {
        panels: panels.iter().zip(&sums).map(|(p, s)| (p, &s[..])).collect(),
        preset,
    };
    files.extend(figures::save(&combined, &dir.join("competition_combined"))?);
    Ok(files)
}

/// A line of `stage_summary.csv`: one method's panel value at one stage, over the seeds.
#[derive(serde::Serialize)]
struct StageSummaryRow {
    panel: String,
    method: String,
    stage: u64,
    seeds: usize,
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
}
