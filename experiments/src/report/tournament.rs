//! A tournament run's summary: per-agent numbers, the pairwise win matrix, per-track records and
//! Bradley–Terry ratings, and the files `report` writes from them.

use super::{RATING_REPS, f, six, write_csv, write_rows};
use crate::figures;
use crate::stats::{self, BtOptions, Estimate, Game};
use anyhow::{Context, Result, ensure};
use arena::run_dir::{self, Outcome, RACES_CSV, RaceRow, RunConfig, RunKind};
use foundation::seeds;
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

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
pub(super) fn seed_label(cfg: &RunConfig) -> String {
    match cfg.meta.get("replicate") {
        Some(r) => format!("seed {r}"),
        None => format!("seed {}", cfg.seed),
    }
}

pub(super) fn preset_of(cfg: &RunConfig) -> String {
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
    let wm_rows: Vec<WinMatrixRow> = (0..k)
        .flat_map(|i| (0..k).map(move |j| (i, j)))
        .filter(|&(i, j)| s.games[i][j] > 0)
        .map(|(i, j)| WinMatrixRow {
            agent: &s.labels[i],
            opponent: &s.labels[j],
            races: s.games[i][j],
            points: s.points[i][j],
            win_ratio: s.win_ratio(i, j).unwrap(),
        })
        .collect();
    out.push(write_rows(&dir.join("win_matrix.csv"), &wm_rows)?);
    let r_rows: Vec<RatingRow> = (0..k)
        .map(|i| RatingRow {
            agent: &s.labels[i],
            rating: s.ratings[i].point,
            ci_low: s.ratings[i].ci[0],
            ci_high: s.ratings[i].ci[1],
            bootstrap_reps: RATING_REPS,
            prior_draws: BtOptions::default().prior_draws,
        })
        .collect();
    out.push(write_rows(&dir.join("ratings.csv"), &r_rows)?);
    out.extend(tournament_figures(dir, s)?);
    Ok(out)
}

/// A line of `win_matrix.csv`: one ordered pairing.
#[derive(Serialize)]
struct WinMatrixRow<'a> {
    agent: &'a str,
    opponent: &'a str,
    races: usize,
    #[serde(serialize_with = "run_dir::shortest::serialize")]
    points: f64,
    #[serde(serialize_with = "six")]
    win_ratio: f64,
}

/// A line of `ratings.csv`: an agent's Bradley–Terry rating (Elo scale) and its bootstrap CI.
#[derive(Serialize)]
struct RatingRow<'a> {
    agent: &'a str,
    #[serde(serialize_with = "six")]
    rating: f64,
    #[serde(serialize_with = "six")]
    ci_low: f64,
    #[serde(serialize_with = "six")]
    ci_high: f64,
    bootstrap_reps: usize,
    #[serde(serialize_with = "run_dir::shortest::serialize")]
    prior_draws: f64,
}

/// A tournament's win matrix and ratings figures.
fn tournament_figures(dir: &Path, s: &TournamentSummary) -> Result<Vec<PathBuf>> {
    let k = s.labels.len();
    let mut out = Vec::new();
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
pub(super) fn sweeps(s: &TournamentSummary) -> Option<String> {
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
