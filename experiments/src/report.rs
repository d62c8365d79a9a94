//! Rebuilds every summary CSV and figure of a run directory from its raw CSVs (`harness report`),
//! so the numbers in a figure always come from the rows beside it.
//!
//! - A tournament directory (`run.json` kind `tournament`, `races.csv`) gets `summary.csv` (per
//!   agent: races, wins, draws, losses, win ratio with draws ½, mean score, …, its rating, and one
//!   `vs <agent>` win-ratio column per opponent: the pairwise win matrix), `win_matrix.csv` (long
//!   form), `ratings.csv` (Bradley–Terry, Elo scale, 95 % bootstrap CI over races), and the figures
//!   `win_matrix.{png,svg}` and `ratings.{png,svg}`.
//! - An eval directory (`scores.csv`) gets `eval_summary.csv`: mean, IQM and rliable's median of
//!   means (with one task, the mean) with 95 % bootstrap CIs over races, and the median race score.
//! - Any other directory is searched (recursively, in sorted order) for run directories; each is
//!   rebuilt, and runs whose `meta` carries `stage` and `replicate` (reproduce's tournaments and
//!   single-agent evals) are combined into panels A–D (docs/protocol.md#figures):
//!   `stage_summary.csv`, `panel_{A,B,C,D}.{png,svg}` and `competition_combined.{png,svg}`, plus
//!   `checkpoint_ratings.csv` (every checkpoint's Bradley–Terry rating within its tournament).
//!   Runs whose `meta` carries `reference` (reproduce's references units) give the panels' dashed
//!   levels instead, written to `reference_levels.csv`. Units that are missing or incomplete are
//!   listed in `missing.txt` and returned.
//!
//! Conventions of the stage panels: an agent's label is its method; B compares every method with
//! the run's `baseline` meta value (default `individual`, else the first agent).

use crate::figures::{self, StagePanel};
use crate::stats::{self, BtOptions, Estimate, Game, Scores};

use anyhow::{Context, Result, ensure};
use arena::run_dir::{
    self, MANIFEST, Outcome, RACES_CSV, RaceRow, RunConfig, RunKind, SCORES_CSV, ScoreRow,
};
use arena::seeds;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The scripted references whose levels panels A–D draw (docs/protocol.md#figures).
pub const REFERENCES: [&str; 2] = ["racer", "random"];
/// Bootstrap replicates for ratings CIs (each replicate is one Bradley–Terry fit).
pub const RATING_REPS: usize = 10_000;
/// Bootstrap replicates for the CIs of eval summaries and panels.
pub const SUMMARY_REPS: usize = stats::DEFAULT_REPS;

pub(crate) fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?;
    dlc::files::write_atomic(path, &bytes)
}

fn f(x: f64) -> String {
    format!("{x:.6}")
}

/// Per-agent tournament numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AgentSummary {
    pub agent: String,
    pub races: usize,
    pub wins: usize,
    pub draws: usize,
    pub losses: usize,
    /// (wins + draws/2) / races.
    pub win_ratio: f64,
    pub mean_score: f64,
    pub mean_tiles: f64,
    pub left_playfield: usize,
    pub finished: usize,
}

impl AgentSummary {
    fn empty(agent: &str) -> Self {
        AgentSummary {
            agent: agent.to_string(),
            races: 0,
            wins: 0,
            draws: 0,
            losses: 0,
            win_ratio: 0.0,
            mean_score: 0.0,
            mean_tiles: 0.0,
            left_playfield: 0,
            finished: 0,
        }
    }

    /// Counts one of the agent's races (sums; [`AgentSummary::finish`] turns them into means).
    fn add(&mut self, row: &RaceRow) {
        self.races += 1;
        match row.outcome {
            Outcome::Win => self.wins += 1,
            Outcome::Draw => self.draws += 1,
            Outcome::Loss => self.losses += 1,
        }
        self.mean_score += row.score;
        self.mean_tiles += row.tiles as f64;
        self.left_playfield += row.left_playfield as usize;
        self.finished += row.finished as usize;
    }

    fn finish(&mut self) {
        if self.races > 0 {
            self.win_ratio = (self.wins as f64 + 0.5 * self.draws as f64) / self.races as f64;
            self.mean_score /= self.races as f64;
            self.mean_tiles /= self.races as f64;
        }
    }
}

/// Everything `report` derives from one tournament's `races.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TournamentSummary {
    pub config: RunConfig,
    pub labels: Vec<String>,
    pub agents: Vec<AgentSummary>,
    /// `points[i][j]`: i's wins + draws/2 against j; `games[i][j]` races between them.
    pub points: Vec<Vec<f64>>,
    pub games: Vec<Vec<usize>>,
    pub ratings: Vec<Estimate>,
    /// Every race as a Bradley–Terry game (car 0's side), in races.csv order.
    pub race_games: Vec<Game>,
    /// `tracks[i][t]`: agent i's races on track t (every pairing races the same tracks).
    pub tracks: Vec<Vec<TrackRecord>>,
}

/// One agent's races on one track of a tournament.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackRecord {
    pub races: usize,
    /// Wins + draws/2.
    pub points: f64,
    pub score_sum: f64,
}

impl TrackRecord {
    pub fn win_ratio(&self) -> f64 {
        self.points / self.races as f64
    }
    pub fn mean_score(&self) -> f64 {
        self.score_sum / self.races as f64
    }
}

impl TournamentSummary {
    pub fn win_ratio(&self, i: usize, j: usize) -> Option<f64> {
        (self.games[i][j] > 0).then(|| self.points[i][j] / self.games[i][j] as f64)
    }
}

/// Reads and summarises a tournament directory (no files written).
pub fn summarize_tournament(dir: &Path) -> Result<TournamentSummary> {
    let config = run_dir::read_config(dir)?;
    ensure!(
        config.kind == RunKind::Tournament,
        "{} is not a tournament run",
        dir.display()
    );
    let path = dir.join(RACES_CSV);
    let rows: Vec<RaceRow> = run_dir::read_rows(&path)?;
    let labels: Vec<String> = config.agents.iter().map(|a| a.label.clone()).collect();
    let idx = |name: &str, line: usize| -> Result<usize> {
        labels.iter().position(|l| l == name).with_context(|| {
            format!(
                "{} line {}: `{name}` is not an agent of this run ({})",
                path.display(),
                line + 2,
                labels.join(", ")
            )
        })
    };
    let k = labels.len();
    let mut acc: Vec<AgentSummary> = labels.iter().map(|l| AgentSummary::empty(l)).collect();
    let mut points = vec![vec![0.0; k]; k];
    let mut games = vec![vec![0usize; k]; k];
    let mut bt_games = Vec::new();
    // Race r of a pairing is on track r/2 (docs/protocol.md#the-round-robin).
    let n_tracks = config.races.div_ceil(2);
    let mut tracks = vec![vec![TrackRecord::default(); n_tracks]; k];
    let expected = config.races * config.pairings().len();
    let mut races_seen = BTreeSet::new();
    for (line, row) in rows.iter().enumerate() {
        let (i, j) = (idx(&row.agent, line)?, idx(&row.opponent, line)?);
        ensure!(
            row.track < n_tracks,
            "{} line {}: track {} is not one of the run's {n_tracks} tracks",
            path.display(),
            line + 2,
            row.track
        );
        let s = row.outcome.points();
        acc[i].add(row);
        let rec = &mut tracks[i][row.track];
        rec.races += 1;
        rec.points += s;
        rec.score_sum += row.score;
        points[i][j] += s;
        games[i][j] += 1;
        races_seen.insert(row.race);
        if row.car == 0 {
            bt_games.push(Game {
                a: i,
                b: j,
                score_a: s,
            });
        }
    }
    ensure!(!bt_games.is_empty(), "{} has no races", path.display());
    ensure!(
        races_seen.len() == expected,
        "{} holds {} of the run's {expected} races: finish the run first (rerun the same command to resume)",
        path.display(),
        races_seen.len()
    );
    acc.iter_mut().for_each(AgentSummary::finish);
    let ratings = stats::bradley_terry_estimates(
        k,
        &bt_games,
        &BtOptions::default(),
        RATING_REPS,
        seeds::ratings_bootstrap(config.seed),
    )?;
    Ok(TournamentSummary {
        config,
        labels,
        agents: acc,
        points,
        games,
        ratings,
        race_games: bt_games,
        tracks,
    })
}

/// How a figure names a run's seed: the experiment's seed index (`replicate` meta, e.g. `s0`) when
/// it has one, not the 64-bit seed derived from it; else the seed the run was given.
fn seed_label(cfg: &RunConfig) -> String {
    match cfg.meta.get("replicate") {
        Some(r) => format!("seed {r}"),
        None => format!("seed {}", cfg.seed),
    }
}

fn preset_of(cfg: &RunConfig) -> String {
    cfg.meta
        .get("preset")
        .cloned()
        .unwrap_or_else(|| "custom".into())
}

/// Writes a tournament's summaries and figures; returns the files written.
pub fn write_tournament(dir: &Path, s: &TournamentSummary) -> Result<Vec<PathBuf>> {
    let k = s.labels.len();
    let mut header: Vec<String> = [
        "agent",
        "races",
        "wins",
        "draws",
        "losses",
        "win_ratio",
        "mean_score",
        "mean_tiles",
        "left_playfield",
        "finished",
        "rating",
        "rating_ci_low",
        "rating_ci_high",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(s.labels.iter().map(|l| format!("vs {l}")));
    let rows: Vec<Vec<String>> = (0..k)
        .map(|i| {
            let a = &s.agents[i];
            let mut r = vec![
                a.agent.clone(),
                a.races.to_string(),
                a.wins.to_string(),
                a.draws.to_string(),
                a.losses.to_string(),
                f(a.win_ratio),
                f(a.mean_score),
                f(a.mean_tiles),
                a.left_playfield.to_string(),
                a.finished.to_string(),
                f(s.ratings[i].point),
                f(s.ratings[i].ci[0]),
                f(s.ratings[i].ci[1]),
            ];
            r.extend((0..k).map(|j| s.win_ratio(i, j).map(f).unwrap_or_default()));
            r
        })
        .collect();
    let mut out = Vec::new();
    let p = dir.join("summary.csv");
    write_csv(&p, &header, &rows)?;
    out.push(p);
    let wm_header: Vec<String> = ["agent", "opponent", "races", "points", "win_ratio"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let wm_rows: Vec<Vec<String>> = (0..k)
        .flat_map(|i| (0..k).map(move |j| (i, j)))
        .filter(|&(i, j)| s.games[i][j] > 0)
        .map(|(i, j)| {
            vec![
                s.labels[i].clone(),
                s.labels[j].clone(),
                s.games[i][j].to_string(),
                s.points[i][j].to_string(),
                f(s.win_ratio(i, j).unwrap()),
            ]
        })
        .collect();
    let p = dir.join("win_matrix.csv");
    write_csv(&p, &wm_header, &wm_rows)?;
    out.push(p);
    let r_header: Vec<String> = [
        "agent",
        "rating",
        "ci_low",
        "ci_high",
        "bootstrap_reps",
        "prior_draws",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let r_rows: Vec<Vec<String>> = (0..k)
        .map(|i| {
            vec![
                s.labels[i].clone(),
                f(s.ratings[i].point),
                f(s.ratings[i].ci[0]),
                f(s.ratings[i].ci[1]),
                RATING_REPS.to_string(),
                BtOptions::default().prior_draws.to_string(),
            ]
        })
        .collect();
    let p = dir.join("ratings.csv");
    write_csv(&p, &r_header, &r_rows)?;
    out.push(p);
    let preset = preset_of(&s.config);
    let ratio: Vec<Vec<Option<f64>>> = (0..k)
        .map(|i| (0..k).map(|j| s.win_ratio(i, j)).collect())
        .collect();
    let total_races = s.config.races * s.config.pairings().len();
    out.extend(figures::save(
        &figures::WinMatrixFigure {
            labels: &s.labels,
            ratio: &ratio,
            races: &s.games,
            title: format!(
                "Win matrix — {total_races} races, {} [{preset}]",
                seed_label(&s.config)
            ),
        },
        &dir.join("win_matrix"),
    )?);
    out.extend(figures::save(
        &figures::IntervalsFigure::ratings(
            &s.labels,
            &s.ratings,
            format!(
                "Bradley–Terry ratings — {total_races} races, {} [{preset}]",
                seed_label(&s.config)
            ),
            sweeps(s),
        ),
        &dir.join("ratings"),
    )?);
    Ok(out)
}

/// A footnote naming the pairings that were clean sweeps: their rating gap comes from the
/// virtual-draw prior alone, and resampling races cannot vary it (a zero-width CI).
fn sweeps(s: &TournamentSummary) -> Option<String> {
    let k = s.labels.len();
    let swept: Vec<String> = (0..k)
        .flat_map(|i| (0..k).map(move |j| (i, j)))
        .filter(|&(i, j)| s.games[i][j] > 0 && s.points[i][j] == s.games[i][j] as f64)
        .map(|(i, j)| {
            format!(
                "{} > {}",
                figures::short_label(&s.labels[i], 20),
                figures::short_label(&s.labels[j], 20)
            )
        })
        .collect();
    (!swept.is_empty()).then(|| {
        format!(
            "Clean sweeps ({}): those gaps are set by the 1-virtual-draw prior and cannot vary under resampling.",
            swept.join(", ")
        )
    })
}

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

fn write_eval(dir: &Path, s: &EvalSummary) -> Result<Vec<PathBuf>> {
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

/// Rebuilds one run directory's summaries and figures.
pub fn rebuild_run(dir: &Path) -> Result<Vec<PathBuf>> {
    let cfg = run_dir::read_config(dir)?;
    // What a report killed mid-write left here (a write of a live process is left alone).
    dlc::files::remove_dead_temp_files(dir)?;
    match cfg.kind {
        RunKind::Tournament => write_tournament(dir, &summarize_tournament(dir)?),
        RunKind::Eval => write_eval(dir, &summarize_eval(dir)?.1),
    }
}

/// What `report` did.
#[derive(Debug, Clone, Default)]
pub struct ReportOutcome {
    pub runs: Vec<PathBuf>,
    pub files: Vec<PathBuf>,
    /// Units named by the stage layout that are absent or incomplete.
    pub missing: Vec<String>,
}

fn find_runs(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    if dir.join(MANIFEST).is_file() {
        out.push(dir.to_path_buf());
        return Ok(());
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for s in subs {
        find_runs(&s, out)?;
    }
    Ok(())
}

/// `harness report --run DIR`.
pub fn rebuild(dir: &Path) -> Result<ReportOutcome> {
    ensure!(dir.is_dir(), "{} is not a directory", dir.display());
    if dir.join(MANIFEST).is_file() {
        // A single run: its errors are the command's errors.
        let files = rebuild_run(dir)?;
        return Ok(ReportOutcome {
            runs: vec![dir.to_path_buf()],
            files,
            missing: vec![],
        });
    }
    dlc::files::remove_dead_temp_files(dir)?;
    let mut runs = Vec::new();
    find_runs(dir, &mut runs)?;
    ensure!(
        !runs.is_empty(),
        "{} holds no run directories (no {MANIFEST} below it)",
        dir.display()
    );
    let mut out = ReportOutcome::default();
    let order = legend_order(&runs)?;
    let grid = stage_grid(dir, &runs, &mut out)?;
    out.missing.extend(missing_units(&grid.units));
    if !grid.checkpoint_ratings.is_empty() {
        out.files
            .push(write_checkpoint_ratings(dir, &grid.checkpoint_ratings)?);
    }
    let grid_preset = grid.preset.clone();
    if !grid.cells.is_empty() {
        let preset = grid.preset.unwrap_or_else(|| "custom".into());
        out.files.extend(write_panels(
            dir,
            &grid.cells,
            &grid.levels,
            &order,
            &preset,
        )?);
    }
    let preset = grid_preset.unwrap_or_else(|| "runs".into());
    out.files
        .push(crate::report_page::write(dir, &runs, &preset)?);
    if out.missing.is_empty() {
        // A stale list from an earlier report would now be wrong.
        let _ = std::fs::remove_file(dir.join("missing.txt"));
    } else {
        let p = dir.join("missing.txt");
        dlc::files::write_atomic(&p, (out.missing.join("\n") + "\n").as_bytes())?;
        out.files.push(p);
    }
    Ok(out)
}

/// Legend and colour order: tournament agents in their given order, then any eval-only agents.
fn legend_order(runs: &[PathBuf]) -> Result<Vec<String>> {
    let mut order: Vec<String> = Vec::new();
    for want in [RunKind::Tournament, RunKind::Eval] {
        for run in runs {
            let cfg = run_dir::read_config(run)?;
            if cfg.kind == want && !cfg.meta.contains_key("reference") {
                for a in &cfg.agents {
                    if !order.contains(&a.label) {
                        order.push(a.label.clone());
                    }
                }
            }
        }
    }
    Ok(order)
}

/// (unit kind, replicate, stage, agent for single-agent units) → completed.
type UnitMap = BTreeMap<(&'static str, String, u64, String), bool>;

/// What the runs of a stage layout (meta `stage` and `replicate`) contribute to the panels.
#[derive(Default)]
struct StageGrid {
    /// (panel, method) → stage → replicate → value.
    cells: PanelCells,
    /// Every checkpoint's rating within its own tournament (checkpoints of different replicates
    /// or stages never meet, so there is no common scale across tournaments to fit jointly).
    checkpoint_ratings: Vec<Vec<String>>,
    units: UnitMap,
    preset: Option<String>,
    /// The dashed levels of the references in panels A–D.
    levels: PanelLevels,
}

/// (panel, agent) → stage → replicate → value.
type ByPanel<S> = BTreeMap<(char, String), BTreeMap<S, BTreeMap<String, f64>>>;
/// The references' levels; the stage is none for a level that holds at every stage.
type PanelLevels = ByPanel<Option<u64>>;

/// Rebuilds every run's own summaries (into `out`) and collects the stage grid from them; a run
/// that fails to summarise is reported in `out.missing`.
fn stage_grid(dir: &Path, runs: &[PathBuf], out: &mut ReportOutcome) -> Result<StageGrid> {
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
        dlc::files::remove_dead_temp_files(run)?;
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
fn add_stage_levels(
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
fn baseline_index(cfg: &RunConfig, s: &TournamentSummary) -> usize {
    cfg.meta
        .get("baseline")
        .and_then(|b| s.labels.iter().position(|l| l == b))
        .or_else(|| s.labels.iter().position(|l| l == "individual"))
        .unwrap_or(0)
}

/// Files `value` under (panel, agent) → stage → replicate, for panel cells (the stage a number)
/// and for reference levels (the stage optional) alike.
fn put<S: Ord>(map: &mut ByPanel<S>, panel: char, agent: &str, stage: S, rep: &str, value: f64) {
    map.entry((panel, agent.to_string()))
        .or_default()
        .entry(stage)
        .or_default()
        .insert(rep.to_string(), value);
}

/// A stage tournament's panels A–C cells and its checkpoints' ratings. B compares every method
/// with the run's `baseline` meta value (default `individual`, else the first agent).
fn add_tournament(
    grid: &mut StageGrid,
    cfg: &RunConfig,
    s: &TournamentSummary,
    stage: u64,
    rep: &str,
    run: &str,
) {
    let b = baseline_index(cfg, s);
    for (i, a) in s.agents.iter().enumerate() {
        grid.checkpoint_ratings.push(vec![
            rep.to_string(),
            stage.to_string(),
            a.agent.clone(),
            f(s.ratings[i].point),
            f(s.ratings[i].ci[0]),
            f(s.ratings[i].ci[1]),
            f(a.win_ratio),
            run.to_string(),
        ]);
        put(&mut grid.cells, 'A', &a.agent, stage, rep, a.win_ratio);
        put(&mut grid.cells, 'C', &a.agent, stage, rep, a.mean_score);
        if let Some(w) = (i != b).then(|| s.win_ratio(i, b)).flatten() {
            put(&mut grid.cells, 'B', &a.agent, stage, rep, w);
        }
    }
}

/// Units missing from the stage grid: every replicate × stage (× agent, for single-agent units)
/// seen anywhere should exist.
fn missing_units(units: &UnitMap) -> Vec<String> {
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

fn write_checkpoint_ratings(dir: &Path, rows: &[Vec<String>]) -> Result<PathBuf> {
    let header: Vec<String> = [
        "replicate",
        "stage",
        "method",
        "rating",
        "ci_low",
        "ci_high",
        "win_ratio",
        "run",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let p = dir.join("checkpoint_ratings.csv");
    write_csv(&p, &header, rows)?;
    Ok(p)
}

type PanelCells = ByPanel<u64>;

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
fn panel_levels(levels: &PanelLevels, tag: char) -> Vec<(String, figures::Level, Vec<LevelRow>)> {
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
type LevelRow = (Option<u64>, usize, f64);

fn write_panels(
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
                level_rows.push(vec![
                    p.tag.clone(),
                    agent.clone(),
                    stage.map(|s| s.to_string()).unwrap_or_default(),
                    reps.to_string(),
                    f(mean),
                ]);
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
            rows.push(vec![
                p.tag.clone(),
                r.method.clone(),
                r.stage.to_string(),
                r.seeds.to_string(),
                f(r.mean.point),
                f(r.mean.ci[0]),
                f(r.mean.ci[1]),
                f(r.iqm.point),
                f(r.iqm.ci[0]),
                f(r.iqm.ci[1]),
            ]);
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
    let header: Vec<String> = [
        "panel",
        "method",
        "stage",
        "seeds",
        "mean",
        "mean_ci_low",
        "mean_ci_high",
        "iqm",
        "iqm_ci_low",
        "iqm_ci_high",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let p = dir.join("stage_summary.csv");
    write_csv(&p, &header, &rows)?;
    files.push(p);
    if !level_rows.is_empty() {
        let header: Vec<String> = ["panel", "agent", "stage", "seeds", "mean"]
            .map(String::from)
            .to_vec();
        let p = dir.join("reference_levels.csv");
        write_csv(&p, &header, &level_rows)?;
        files.push(p);
    }
    let combined = figures::CombinedFigure {
        panels: panels.iter().zip(&sums).map(|(p, s)| (p, &s[..])).collect(),
        preset,
    };
    files.extend(figures::save(&combined, &dir.join("competition_combined"))?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Table;
    use arena::run_dir::RunConfig;
    use arena::{eval, tournament};
    use baselines::{Registry, parse_labeled_list as entries_from_list};

    /// A reproduce-shaped tree: 2 replicates × 2 stages of tournaments and evals, scripted agents
    /// standing in for the methods; one unit left out on purpose.
    #[test]
    fn stage_tree_gives_panels_and_names_missing_units() {
        let root = std::env::temp_dir().join(format!("mcr-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let reg = Registry::builtin();
        for rep in 0..2u64 {
            for stage in [0u64, 50] {
                let speed = 20 + stage / 2;
                let agents = entries_from_list(&format!(
                    "individual@pure-pursuit:speed={speed},joint@random:seed={rep},dlc@racer"
                ))
                .unwrap();
                let mut meta = BTreeMap::new();
                meta.insert("preset".to_string(), "test".to_string());
                meta.insert("stage".to_string(), stage.to_string());
                meta.insert("replicate".to_string(), rep.to_string());
                let mut t = RunConfig::tournament(agents.clone(), 2, rep);
                t.max_steps = 80;
                t.meta = meta.clone();
                tournament::run(
                    &t,
                    &root.join(format!("t/seed-{rep}/stage-{stage}")),
                    &reg,
                    false,
                )
                .unwrap();
                // The references against the stage's three "methods".
                let mut refs = t.clone();
                refs.field = Some(3);
                refs.agents
                    .extend(entries_from_list("racer,random").unwrap());
                refs.meta.insert("reference".into(), "against".into());
                tournament::run(
                    &refs,
                    &root.join(format!("r/seed-{rep}/stage-{stage}")),
                    &reg,
                    false,
                )
                .unwrap();
                for a in &agents {
                    if rep == 1 && stage == 50 && a.label == "joint" {
                        continue; // a missing single-agent unit
                    }
                    let mut e = RunConfig::eval(a.clone(), 2, rep);
                    e.max_steps = 80;
                    e.meta = meta.clone();
                    eval::run(
                        &e,
                        &root.join(format!("s/seed-{rep}/stage-{stage}/{}", a.label)),
                        &reg,
                        false,
                    )
                    .unwrap();
                }
            }
        }
        let out = rebuild(&root).unwrap();
        assert_eq!(out.runs.len(), 4 + 4 + 11);
        // The references runs give A and B a level per stage and no cell of their own.
        let levels = Table::read(&root.join("reference_levels.csv")).unwrap();
        let keys: Vec<String> = levels.rows.iter().map(|r| r[..4].join(" ")).collect();
        let want: Vec<String> = ["A", "B"]
            .iter()
            .flat_map(|p| {
                ["racer", "random"]
                    .iter()
                    .flat_map(move |a| ["0", "50"].map(|s| format!("{p} {a} {s} 2")))
            })
            .collect();
        assert_eq!(keys, want);
        let t = Table::read(&root.join("stage_summary.csv")).unwrap();
        let panels: std::collections::BTreeSet<&str> =
            t.rows.iter().map(|r| r[0].as_str()).collect();
        assert_eq!(panels.into_iter().collect::<Vec<_>>(), ["A", "B", "C", "D"]);
        // Panel A: 3 methods × 2 stages; B: joint and dlc only (vs individual).
        assert_eq!(t.rows.iter().filter(|r| r[0] == "A").count(), 6);
        assert!(
            t.rows
                .iter()
                .filter(|r| r[0] == "B")
                .all(|r| r[1] != "individual")
        );
        // Win ratios of a tournament's methods average to 1/2 (draws half).
        let a: Vec<f64> = t
            .rows
            .iter()
            .filter(|r| r[0] == "A" && r[2] == "0")
            .map(|r| r[4].parse().unwrap())
            .collect();
        assert!((a.iter().sum::<f64>() / 3.0 - 0.5).abs() < 1e-9);
        // D at stage 50 for joint has only one seed.
        let d: Vec<&Vec<String>> = t
            .rows
            .iter()
            .filter(|r| r[0] == "D" && r[1] == "joint" && r[2] == "50")
            .collect();
        assert_eq!(d[0][3], "1");
        for f in [
            "competition_combined.png",
            "competition_combined.svg",
            "panel_A.png",
            "panel_D.svg",
        ] {
            assert!(root.join(f).is_file(), "{f}");
        }
        let missing = std::fs::read_to_string(root.join("missing.txt")).unwrap();
        assert_eq!(
            out.missing,
            vec!["single replicate 1 stage 50 agent joint: no run directory".to_string()]
        );
        assert!(missing.contains("single replicate 1 stage 50 agent joint"));
        std::fs::remove_dir_all(&root).unwrap();
    }
}
