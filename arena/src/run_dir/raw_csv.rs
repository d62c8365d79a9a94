//! The raw CSVs a run appends to (`races.csv` of a tournament, `scores.csv` of an evaluation):
//! their columns, a finished race's rows, and the torn-tail resume that reads back the complete
//! races of an interrupted run.

use super::{Job, RunConfig, RunKind};
use crate::race::RaceResult;
use anyhow::{Context, Result, ensure};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub const RACES_CSV: &str = "races.csv";
pub const SCORES_CSV: &str = "scores.csv";

/// One car's row of a tournament race, a line of `races.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RaceRow {
    pub race: usize,
    pub pairing: usize,
    pub race_in_pairing: usize,
    /// The track's index in the run: race r of a pairing is on track r/2.
    pub track: usize,
    pub track_seed: u64,
    pub swapped: bool,
    pub direction: env::Direction,
    pub car: usize,
    pub start_slot: usize,
    pub agent: String,
    pub opponent: String,
    /// The race's score of the car (its summed reward).
    #[serde(with = "shortest")]
    pub score: f64,
    #[serde(with = "shortest")]
    pub env_score: f64,
    pub tiles: usize,
    pub n_tiles: usize,
    pub left_playfield: bool,
    pub finished: bool,
    pub steps: u32,
    pub outcome: Outcome,
    /// The winner's label, empty for a draw.
    pub winner: String,
}

/// A car's outcome of a race: the higher score wins, equal ones (within `TIE_EPS`) draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Win,
    Draw,
    Loss,
}

impl Outcome {
    /// The points of the outcome: 1, ½ or 0.
    pub fn points(self) -> f64 {
        match self {
            Outcome::Win => 1.0,
            Outcome::Draw => 0.5,
            Outcome::Loss => 0.0,
        }
    }
}

/// One race of a single-agent evaluation, a line of `scores.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoreRow {
    pub race: usize,
    pub track: usize,
    pub track_seed: u64,
    pub direction: env::Direction,
    pub agent: String,
    #[serde(with = "shortest")]
    pub score: f64,
    #[serde(with = "shortest")]
    pub env_score: f64,
    pub tiles: usize,
    pub n_tiles: usize,
    pub left_playfield: bool,
    pub finished: bool,
    pub steps: u32,
}

/// A row type of a raw CSV: its columns, in the struct's field order.
pub trait RawRow: Serialize + DeserializeOwned {
    const HEADER: &'static [&'static str];
}

impl RawRow for RaceRow {
    const HEADER: &'static [&'static str] = &[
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
    ];
}

impl RawRow for ScoreRow {
    const HEADER: &'static [&'static str] = &[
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
    ];
}

/// Floats in Rust's shortest round-trip form (`Display`), the form the raw CSVs have always had;
/// the summaries' exact floats use it too.
pub mod shortest {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(x)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d)
    }
}

/// Raw CSV header of a run kind.
pub fn header(kind: RunKind) -> &'static [&'static str] {
    match kind {
        RunKind::Tournament => RaceRow::HEADER,
        RunKind::Eval => ScoreRow::HEADER,
    }
}

pub fn file_name(kind: RunKind) -> &'static str {
    match kind {
        RunKind::Tournament => RACES_CSV,
        RunKind::Eval => SCORES_CSV,
    }
}

/// The typed rows of one finished tournament race (one per car).
pub fn race_rows(cfg: &RunConfig, job: &Job, r: &RaceResult) -> Vec<RaceRow> {
    let label = |i: usize| cfg.agents[i].label.clone();
    (0..job.cars.len())
        .map(|c| {
            let car = &r.cars[c];
            RaceRow {
                race: job.race,
                pairing: job.pairing,
                race_in_pairing: job.race_in_pairing,
                track: job.track,
                track_seed: job.setup.track_seed,
                swapped: job.swapped,
                direction: r.direction,
                car: c,
                start_slot: car.start_slot,
                agent: label(job.cars[c]),
                opponent: label(job.cars[1 - c]),
                score: car.total_reward,
                env_score: car.env_score,
                tiles: car.tiles,
                n_tiles: r.n_tiles,
                left_playfield: car.left_playfield,
                finished: car.finished,
                steps: r.steps,
                outcome: match r.winner {
                    None => Outcome::Draw,
                    Some(w) if w == c => Outcome::Win,
                    Some(_) => Outcome::Loss,
                },
                winner: r.winner_agent.clone().unwrap_or_default(),
            }
        })
        .collect()
}

/// The typed rows of one finished evaluation race (one per car).
pub fn score_rows(cfg: &RunConfig, job: &Job, r: &RaceResult) -> Vec<ScoreRow> {
    (0..job.cars.len())
        .map(|c| {
            let car = &r.cars[c];
            ScoreRow {
                race: job.race,
                track: job.track,
                track_seed: job.setup.track_seed,
                direction: r.direction,
                agent: cfg.agents[job.cars[c]].label.clone(),
                score: car.total_reward,
                env_score: car.env_score,
                tiles: car.tiles,
                n_tiles: r.n_tiles,
                left_playfield: car.left_playfield,
                finished: car.finished,
                steps: r.steps,
            }
        })
        .collect()
}

/// One finished race's lines of its run's raw CSV, without the header.
pub fn race_bytes(cfg: &RunConfig, job: &Job, r: &RaceResult) -> Result<Vec<u8>> {
    match cfg.kind {
        RunKind::Tournament => csv_bytes(None, &race_rows(cfg, job, r)),
        RunKind::Eval => csv_bytes(None, &score_rows(cfg, job, r)),
    }
}

/// Rows as CSV lines, after `header` if given.
pub fn csv_bytes<R: Serialize>(header: Option<&[&str]>, rows: &[R]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    if let Some(h) = header {
        w.write_record(h)?;
    }
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))
}

/// Every row of a finished run's raw CSV, read by type; the error names the file and line of a row
/// that does not parse.
pub fn read_rows<R: RawRow>(path: &Path) -> Result<Vec<R>> {
    let mut rd =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    check_header(path, rd.headers()?, R::HEADER)?;
    rd.deserialize()
        .enumerate()
        .map(|(i, row)| row.with_context(|| format!("{} line {}", path.display(), i + 2)))
        .collect()
}

fn check_header(path: &Path, got: &csv::StringRecord, want: &[&str]) -> Result<()> {
    ensure!(
        got.iter().eq(want.iter().copied()),
        "{} has columns {:?}, expected {:?}: it was written by another version; move it away",
        path.display(),
        got.iter().collect::<Vec<_>>(),
        want
    );
    Ok(())
}

/// The complete races of a raw CSV, each as its lines: drops a torn last line and races with
/// missing rows. The lines are the ones written, byte for byte.
pub fn read_complete(
    path: &Path,
    header: &[&str],
    cars_per_race: usize,
) -> Result<BTreeMap<usize, Vec<u8>>> {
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
        check_header(path, rd.headers()?, header)?;
    }
    let mut races: BTreeMap<usize, Vec<csv::StringRecord>> = BTreeMap::new();
    for rec in rd.records() {
        let Ok(rec) = rec else { continue };
        if rec.len() != header.len() {
            continue;
        }
        let Ok(race) = rec[0].parse::<usize>() else {
            continue;
        };
        races.entry(race).or_default().push(rec);
    }
    races.retain(|_, rows| rows.len() == cars_per_race);
    races
        .into_iter()
        .map(|(race, recs)| {
            let mut w = csv::Writer::from_writer(Vec::new());
            for r in &recs {
                w.write_record(r)?;
            }
            Ok((
                race,
                w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?,
            ))
        })
        .collect()
}

/// [`read_complete`]'s races, read by type.
pub fn read_complete_rows<R: RawRow>(
    path: &Path,
    cars_per_race: usize,
) -> Result<BTreeMap<usize, Vec<R>>> {
    read_complete(path, R::HEADER, cars_per_race)?
        .into_iter()
        .map(|(race, bytes)| {
            let rows = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(bytes.as_slice())
                .deserialize()
                .collect::<Result<Vec<R>, _>>()
                .with_context(|| format!("{} race {race}", path.display()))?;
            Ok((race, rows))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn race_row() -> RaceRow {
        RaceRow {
            race: 3,
            pairing: 1,
            race_in_pairing: 0,
            track: 0,
            track_seed: 12345678901234567890,
            swapped: false,
            direction: env::Direction::Cw,
            car: 1,
            start_slot: 0,
            agent: "a, \"quoted\"".into(),
            opponent: "b".into(),
            score: -0.30000000000000004,
            env_score: 1e21,
            tiles: 7,
            n_tiles: 300,
            left_playfield: true,
            finished: false,
            steps: 1000,
            outcome: Outcome::Draw,
            winner: String::new(),
        }
    }

    /// The serde field names are the header, in order, and a row reads back equal to itself with
    /// its floats in `Display` form (`1e21` stays `1000000000000000000000`).
    #[test]
    fn rows_have_their_header_and_round_trip() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(race_row()).unwrap();
        let bytes = w.into_inner().unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        let (head, line) = text.split_once('\n').unwrap();
        assert_eq!(head, RaceRow::HEADER.join(","));
        assert_eq!(
            line,
            "3,1,0,0,12345678901234567890,false,cw,1,0,\"a, \"\"quoted\"\"\",b,-0.30000000000000004,\
             1000000000000000000000,7,300,true,false,1000,draw,\n"
        );
        let dir = std::env::temp_dir().join(format!("mcr-raw-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(RACES_CSV);
        std::fs::write(&p, &bytes).unwrap();
        assert_eq!(read_rows::<RaceRow>(&p).unwrap(), vec![race_row()]);
        // Another version's columns are refused by name.
        std::fs::write(&p, text.replace("outcome", "result")).unwrap();
        let e = read_rows::<RaceRow>(&p).unwrap_err().to_string();
        assert!(e.contains("written by another version"), "{e}");
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(ScoreRow {
            race: 0,
            track: 0,
            track_seed: 1,
            direction: env::Direction::Ccw,
            agent: "x".into(),
            score: 1.0,
            env_score: 2.5,
            tiles: 1,
            n_tiles: 2,
            left_playfield: false,
            finished: true,
            steps: 3,
        })
        .unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            format!(
                "{}\n0,0,1,ccw,x,1,2.5,1,2,false,true,3\n",
                ScoreRow::HEADER.join(",")
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
