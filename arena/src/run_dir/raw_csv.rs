//! The raw CSVs a run appends to (`races.csv` of a tournament, `scores.csv` of an evaluation):
//! their columns, a finished race's rows, and the torn-tail resume that reads back the complete
//! races of an interrupted run.

use super::{Job, RunConfig, RunKind};
use crate::race::RaceResult;
use anyhow::{Context, Result, ensure};
use std::collections::BTreeMap;
use std::path::Path;

pub const RACES_CSV: &str = "races.csv";
pub const SCORES_CSV: &str = "scores.csv";

/// Raw CSV header of a run kind.
pub fn header(kind: RunKind) -> &'static [&'static str] {
    match kind {
        RunKind::Tournament => &[
            "race",
            "pairing",
            "race_in_pairing",
            "track",
            "track_seed",
            "swapped",
            "direction",
            "car",
            "start_slot",
            "agent",
            "opponent",
            "score",
            "env_score",
            "tiles",
            "n_tiles",
            "left_playfield",
            "finished",
            "steps",
            "outcome",
            "winner",
        ],
        RunKind::Eval => &[
            "race",
            "track",
            "track_seed",
            "direction",
            "agent",
            "score",
            "env_score",
            "tiles",
            "n_tiles",
            "left_playfield",
            "finished",
            "steps",
        ],
    }
}

pub fn file_name(kind: RunKind) -> &'static str {
    match kind {
        RunKind::Tournament => RACES_CSV,
        RunKind::Eval => SCORES_CSV,
    }
}

fn dir_name(d: env::Direction) -> &'static str {
    match d {
        env::Direction::Ccw => "ccw",
        env::Direction::Cw => "cw",
    }
}

/// The CSV rows of one finished race (one per car). Floats use Rust's shortest round-trip form.
pub fn rows(cfg: &RunConfig, job: &Job, r: &RaceResult) -> Vec<Vec<String>> {
    let label = |i: usize| cfg.agents[i].label.clone();
    (0..job.cars.len())
        .map(|c| {
            let car = &r.cars[c];
            match cfg.kind {
                RunKind::Tournament => {
                    let outcome = match r.winner {
                        None => "draw",
                        Some(w) if w == c => "win",
                        Some(_) => "loss",
                    };
                    vec![
                        job.race.to_string(),
                        job.pairing.to_string(),
                        job.race_in_pairing.to_string(),
                        job.track.to_string(),
                        job.setup.track_seed.to_string(),
                        job.swapped.to_string(),
                        dir_name(r.direction).into(),
                        c.to_string(),
                        car.start_slot.to_string(),
                        label(job.cars[c]),
                        label(job.cars[1 - c]),
                        car.total_reward.to_string(),
                        car.env_score.to_string(),
                        car.tiles.to_string(),
                        r.n_tiles.to_string(),
                        car.left_playfield.to_string(),
                        car.finished.to_string(),
                        r.steps.to_string(),
                        outcome.into(),
                        r.winner_agent.clone().unwrap_or_default(),
                    ]
                }
                RunKind::Eval => vec![
                    job.race.to_string(),
                    job.track.to_string(),
                    job.setup.track_seed.to_string(),
                    dir_name(r.direction).into(),
                    label(job.cars[c]),
                    car.total_reward.to_string(),
                    car.env_score.to_string(),
                    car.tiles.to_string(),
                    r.n_tiles.to_string(),
                    car.left_playfield.to_string(),
                    car.finished.to_string(),
                    r.steps.to_string(),
                ],
            }
        })
        .collect()
}

pub fn csv_bytes(header: Option<&[&str]>, rows: &[Vec<String>]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    if let Some(h) = header {
        w.write_record(h)?;
    }
    for r in rows {
        w.write_record(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))
}

/// Reads the complete races of a raw CSV: drops a torn last line and races with missing rows.
pub fn read_complete(
    path: &Path,
    header: &[&str],
    cars_per_race: usize,
) -> Result<BTreeMap<usize, Vec<Vec<String>>>> {
    let mut bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    match bytes.iter().rposition(|&b| b == b'\n') {
        Some(i) => bytes.truncate(i + 1),
        None => bytes.clear(),
    }
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(bytes.as_slice());
    if !bytes.is_empty() {
        let h: Vec<String> = rd.headers()?.iter().map(String::from).collect();
        ensure!(
            h == header,
            "{} has columns {:?}, expected {:?}: it was written by another version; move it away",
            path.display(),
            h,
            header
        );
    }
    let mut races: BTreeMap<usize, Vec<Vec<String>>> = BTreeMap::new();
    for rec in rd.records() {
        let Ok(rec) = rec else { continue };
        if rec.len() != header.len() {
            continue;
        }
        let Ok(race) = rec[0].parse::<usize>() else {
            continue;
        };
        races
            .entry(race)
            .or_default()
            .push(rec.iter().map(String::from).collect());
    }
    races.retain(|_, rows| rows.len() == cars_per_race);
    Ok(races)
}
