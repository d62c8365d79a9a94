//! Round-robin tournaments (docs/protocol.md#the-round-robin) and the run-directory engine they
//! share with single-agent evaluations (`eval.rs`).
//!
//! # Design
//! Pairings are the agent pairs (a, b), a < b in the order given, numbered in that order. Race r
//! (0-based) of a pairing is on track ⌊r/2⌋; even races put a in car 0, odd races swap the start
//! slots (b in car 0). Track seeds are [`race::track_seed`]`(seed, track)`, the same for every pairing,
//! so the design is paired; agent reset seeds are [`race::agent_seed`]`(seed, pairing, r, car)`.
//! The start order is `identity` by default so that "car 0" really is the first grid slot;
//! the direction is `random` (the original's default), drawn by the env from the track seed, so
//! both races of a track share it.
//!
//! # Run directories
//! `DIR/run.json` holds the full [`RunConfig`]. Starting a run in a directory that holds another
//! config is an error and nothing is touched; the same config resumes. Races are appended to the
//! raw CSV as they finish, all rows of a race in one write, so an interrupted run leaves complete
//! races plus at most one torn tail, which the resume drops (a race with missing rows is re-run).
//! When all races are in, the raw CSV is rewritten sorted by race (atomically), so its bytes do
//! not depend on thread count or completion order; the summaries and figures are then rebuilt
//! from it by `report`.

use crate::race::{self, DirectionChoice, RaceResult, RaceSetup, StartChoice};
use anyhow::{Context, Result, bail, ensure};
use baselines::{AgentSpec, Registry};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The manifest's format version.
pub const RUN_FORMAT: u32 = 1;
pub const MANIFEST: &str = "run.json";
pub const RACES_CSV: &str = "races.csv";
pub const SCORES_CSV: &str = "scores.csv";

/// What kind of unit a run directory holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunKind {
    Tournament,
    Eval,
}

/// An agent of a run: the label it is reported under (unique in the run) and its spec.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AgentEntry {
    pub label: String,
    pub spec: String,
}

/// Everything that determines a run's rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub kind: RunKind,
    pub agents: Vec<AgentEntry>,
    /// Races per pairing (tournament) or races in total (eval).
    pub races: usize,
    pub seed: u64,
    pub direction: DirectionChoice,
    pub start_order: StartChoice,
    pub max_steps: u32,
    /// Free labels carried into reports, e.g. `preset`, `stage`, `replicate`, `baseline`.
    #[serde(default)]
    pub meta: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    config: RunConfig,
}

impl RunConfig {
    /// A tournament config with the protocol's defaults.
    pub fn tournament(agents: Vec<AgentEntry>, races_per_pairing: usize, seed: u64) -> Self {
        Self {
            kind: RunKind::Tournament,
            agents,
            races: races_per_pairing,
            seed,
            direction: DirectionChoice::Random,
            start_order: StartChoice::Identity,
            max_steps: 1000,
            meta: BTreeMap::new(),
        }
    }

    /// A single-agent evaluation config (num_agents = 1).
    pub fn eval(agent: AgentEntry, races: usize, seed: u64) -> Self {
        Self {
            kind: RunKind::Eval,
            agents: vec![agent],
            ..Self::tournament(vec![], races, seed)
        }
    }

    /// Checks the config and every agent spec before anything runs.
    pub fn validate(&self, registry: &Registry) -> Result<Vec<AgentSpec>> {
        ensure!(
            self.max_steps > 0,
            "max_steps must be at least 1 (the original's TimeLimit is 1000)"
        );
        let mut seen = BTreeSet::new();
        let mut specs = Vec::new();
        for a in &self.agents {
            ensure!(
                seen.insert(a.label.clone()),
                "agent `{}` appears twice; each agent must be distinct (e.g. random:seed=1,random:seed=2)",
                a.label
            );
            specs.push(registry.check(&a.spec).map_err(anyhow::Error::from)?);
        }
        match self.kind {
            RunKind::Tournament => {
                ensure!(
                    self.agents.len() >= 2,
                    "a tournament needs at least two agents (got {})",
                    self.agents.len()
                );
                ensure!(
                    self.races >= 2 && self.races.is_multiple_of(2),
                    "--races-per-pairing must be a positive even number (each track is raced twice with the start \
                     slots swapped), got {}",
                    self.races
                );
            }
            RunKind::Eval => {
                ensure!(
                    self.agents.len() == 1,
                    "an evaluation has exactly one agent"
                );
                ensure!(
                    self.races >= 1,
                    "--races must be at least 1, got {}",
                    self.races
                );
            }
        }
        Ok(specs)
    }

    /// The pairings (a, b) with a < b, in order.
    pub fn pairings(&self) -> Vec<(usize, usize)> {
        let k = self.agents.len();
        (0..k)
            .flat_map(|a| (a + 1..k).map(move |b| (a, b)))
            .collect()
    }
}

/// One race of a run with the context its CSV rows need.
#[derive(Debug, Clone)]
pub struct Job {
    pub race: usize,
    pub pairing: usize,
    pub race_in_pairing: usize,
    pub track: usize,
    pub swapped: bool,
    /// Indices into the config's agents, one per car.
    pub cars: Vec<usize>,
    pub setup: RaceSetup,
}

/// The races of a config, in race order.
pub fn jobs(cfg: &RunConfig) -> Vec<Job> {
    let setup = |track: usize, pairing: usize, r: usize, n: usize| RaceSetup {
        track_seed: race::track_seed(cfg.seed, track as u64),
        direction: cfg.direction,
        start_order: cfg.start_order,
        agent_seeds: (0..n)
            .map(|c| race::agent_seed(cfg.seed, pairing as u64, r as u64, c as u64))
            .collect(),
        max_steps: cfg.max_steps,
    };
    match cfg.kind {
        RunKind::Tournament => {
            let n = cfg.races;
            cfg.pairings()
                .into_iter()
                .enumerate()
                .flat_map(|(p, (a, b))| {
                    (0..n).map(move |r| {
                        let swapped = r % 2 == 1;
                        Job {
                            race: p * n + r,
                            pairing: p,
                            race_in_pairing: r,
                            track: r / 2,
                            swapped,
                            cars: if swapped { vec![b, a] } else { vec![a, b] },
                            setup: setup(r / 2, p, r, 2),
                        }
                    })
                })
                .collect()
        }
        RunKind::Eval => (0..cfg.races)
            .map(|r| Job {
                race: r,
                pairing: 0,
                race_in_pairing: r,
                track: r,
                swapped: false,
                cars: vec![0],
                setup: setup(r, 0, r, 1),
            })
            .collect(),
    }
}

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

fn raw_csv(kind: RunKind) -> &'static str {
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

fn csv_bytes(header: Option<&[&str]>, rows: &[Vec<String>]) -> Result<Vec<u8>> {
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
fn read_complete(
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

/// Progress: an indicatif bar on a terminal, plain lines (about every 10 %) otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    done: std::sync::atomic::AtomicU64,
    what: String,
    start: std::time::Instant,
}

impl Progress {
    pub fn new(what: &str, total: u64, already: u64, enabled: bool) -> Self {
        let bar = if enabled && std::io::stderr().is_terminal() {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} [{bar:40}] {pos}/{len} races, {per_sec}, eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_message(what.to_string());
            b.set_position(already);
            Some(b)
        } else {
            if enabled {
                eprintln!("{what}: {already}/{total} races already done");
            }
            None
        };
        Self {
            bar,
            total,
            done: std::sync::atomic::AtomicU64::new(already),
            what: if enabled {
                what.to_string()
            } else {
                String::new()
            },
            start: std::time::Instant::now(),
        }
    }

    pub fn inc(&self) {
        let d = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if let Some(b) = &self.bar {
            b.inc(1);
        } else if !self.what.is_empty() {
            let step = (self.total / 10).max(1);
            if d.is_multiple_of(step) || d == self.total {
                eprintln!(
                    "{}: {d}/{} races ({:.1} s)",
                    self.what,
                    self.total,
                    self.start.elapsed().as_secs_f64()
                );
            }
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}

/// What a finished [`execute`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    pub dir: PathBuf,
    pub races_total: usize,
    pub races_run: usize,
    pub seconds: f64,
}

impl RunOutcome {
    /// Races run per second of wall time in this invocation.
    pub fn races_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.races_run as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Prepares `dir` for `cfg`: creates it, or checks that it holds the same config (resume).
pub fn open_run_dir(dir: &Path, cfg: &RunConfig) -> Result<()> {
    let manifest_path = dir.join(MANIFEST);
    let want = Manifest {
        format: RUN_FORMAT,
        config: cfg.clone(),
    };
    if manifest_path.exists() {
        let text = std::fs::read_to_string(&manifest_path)
            .with_context(|| format!("reading {}", manifest_path.display()))?;
        let have: Manifest = serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is not a run manifest of this harness",
                manifest_path.display()
            )
        })?;
        if have != want {
            bail!(
                "{} holds a different run; refusing to touch it (use another --out, or delete it).\n  existing: {}\n  requested: {}",
                dir.display(),
                serde_json::to_string(&have.config)?,
                serde_json::to_string(&want.config)?
            );
        }
        return Ok(());
    }
    if dir.exists() {
        let mut entries =
            std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
        ensure!(
            entries.next().is_none(),
            "{} exists, is not empty and has no {MANIFEST}: it is not a run of this harness; refusing to write into it",
            dir.display()
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    crate::io::write_atomic(
        &manifest_path,
        serde_json::to_string_pretty(&want)?.as_bytes(),
    )
}

/// Reads a run directory's config.
pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let p = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&p)
        .with_context(|| format!("{} is not a run directory (no {MANIFEST})", dir.display()))?;
    let m: Manifest =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
    ensure!(
        m.format == RUN_FORMAT,
        "{} has format {}, this harness reads {RUN_FORMAT}",
        p.display(),
        m.format
    );
    Ok(m.config)
}

/// Runs (or resumes) every race of `cfg` into `dir`, in parallel on the current rayon pool, then
/// writes the sorted raw CSV. Does not build summaries (see `report::rebuild`).
pub fn execute(
    cfg: &RunConfig,
    dir: &Path,
    registry: &Registry,
    progress: bool,
) -> Result<RunOutcome> {
    let specs = cfg.validate(registry)?;
    open_run_dir(dir, cfg)?;
    let header = header(cfg.kind);
    let path = dir.join(raw_csv(cfg.kind));
    let all = jobs(cfg);
    let cars_per_race = all.first().map(|j| j.cars.len()).unwrap_or(1);
    let mut done = if path.exists() {
        read_complete(&path, header, cars_per_race)?
    } else {
        BTreeMap::new()
    };
    done.retain(|race, _| *race < all.len());
    // Start the append log from exactly the complete races (drops any torn tail).
    let existing: Vec<Vec<String>> = done.values().flatten().cloned().collect();
    crate::io::write_atomic(&path, &csv_bytes(Some(header), &existing)?)?;
    let pending: Vec<&Job> = all.iter().filter(|j| !done.contains_key(&j.race)).collect();
    let what = format!("{:?} {}", cfg.kind, dir.display()).to_lowercase();
    let bar = Progress::new(&what, all.len() as u64, done.len() as u64, progress);
    let log = Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?,
    );
    let start = std::time::Instant::now();
    let new: Vec<(usize, Vec<Vec<String>>)> = pending
        .par_iter()
        .map(|job| -> Result<(usize, Vec<Vec<String>>)> {
            let agents: Vec<(String, AgentSpec)> = job
                .cars
                .iter()
                .map(|&i| (cfg.agents[i].label.clone(), specs[i].clone()))
                .collect();
            let result =
                race::run_race(registry, &agents, &job.setup, None).with_context(|| {
                    format!("race {} (track seed {})", job.race, job.setup.track_seed)
                })?;
            let rows = rows(cfg, job, &result);
            let bytes = csv_bytes(None, &rows)?;
            {
                let mut f = log.lock().expect("log lock");
                f.write_all(&bytes)
                    .with_context(|| format!("appending to {}", path.display()))?;
                f.flush()?;
            }
            bar.inc();
            Ok((job.race, rows))
        })
        .collect::<Result<_>>()?;
    bar.finish();
    let seconds = start.elapsed().as_secs_f64();
    drop(log);
    for (race, rows) in new.iter().cloned() {
        done.insert(race, rows);
    }
    ensure!(
        done.len() == all.len(),
        "internal: {} of {} races recorded",
        done.len(),
        all.len()
    );
    let sorted: Vec<Vec<String>> = done.into_values().flatten().collect();
    crate::io::write_atomic(&path, &csv_bytes(Some(header), &sorted)?)?;
    Ok(RunOutcome {
        dir: dir.to_path_buf(),
        races_total: all.len(),
        races_run: new.len(),
        seconds,
    })
}

/// Runs a tournament and rebuilds its summaries, ratings and figures.
pub fn run(cfg: &RunConfig, dir: &Path, registry: &Registry, progress: bool) -> Result<RunOutcome> {
    ensure!(
        cfg.kind == RunKind::Tournament,
        "tournament::run needs a tournament config"
    );
    let out = execute(cfg, dir, registry, progress)?;
    crate::report::rebuild_run(dir)?;
    Ok(out)
}

/// Agent entries from a `--agents` list. Each entry is `SPEC` (labelled by the spec string itself)
/// or `LABEL@SPEC` (e.g. `dlc@checkpoint:runs/x/stage-500.ckpt`), so reports can name methods.
pub fn entries_from_list(list: &str) -> Result<Vec<AgentEntry>> {
    let specs = baselines::parse_agent_list(list).map_err(anyhow::Error::from)?;
    specs
        .iter()
        .map(|s| {
            let raw = s.to_string();
            match raw.split_once('@') {
                Some((label, spec)) if !label.contains(':') => {
                    ensure!(
                        !label.trim().is_empty() && !spec.trim().is_empty(),
                        "agent entry {raw:?}: write LABEL@SPEC"
                    );
                    Ok(AgentEntry {
                        label: label.trim().to_string(),
                        spec: spec.trim().to_string(),
                    })
                }
                _ => Ok(AgentEntry {
                    label: raw.clone(),
                    spec: raw,
                }),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> RunConfig {
        let agents = entries_from_list("random,pure-pursuit,racer").unwrap();
        let mut c = RunConfig::tournament(agents, 4, 11);
        c.max_steps = 120;
        c
    }

    #[test]
    fn design_is_paired_and_swapped() {
        let c = cfg();
        let j = jobs(&c);
        assert_eq!(j.len(), 12);
        assert_eq!(c.pairings(), vec![(0, 1), (0, 2), (1, 2)]);
        // Same track seeds in every pairing; slots swapped on odd races.
        for p in 0..3 {
            for r in 0..4 {
                let job = &j[p * 4 + r];
                assert_eq!(job.race, p * 4 + r);
                assert_eq!(job.setup.track_seed, j[r].setup.track_seed);
                assert_eq!(job.swapped, r % 2 == 1);
            }
        }
        assert_eq!(j[1].cars, vec![1, 0]);
        assert_eq!(j[0].setup.track_seed, j[1].setup.track_seed);
        assert_ne!(j[0].setup.track_seed, j[2].setup.track_seed);
    }

    #[test]
    fn labels() {
        let e = entries_from_list("dlc@racer:vmax=50,lat=100,pure-pursuit,joint@random:seed=2")
            .unwrap();
        assert_eq!(
            e[0],
            AgentEntry {
                label: "dlc".into(),
                spec: "racer:vmax=50,lat=100".into()
            }
        );
        assert_eq!(
            e[1],
            AgentEntry {
                label: "pure-pursuit".into(),
                spec: "pure-pursuit".into()
            }
        );
        assert_eq!(
            e[2],
            AgentEntry {
                label: "joint".into(),
                spec: "random:seed=2".into()
            }
        );
        assert!(entries_from_list("@racer").is_err());
    }

    #[test]
    fn bad_configs_are_rejected_with_what_is_valid() {
        let r = Registry::builtin();
        let mut c = cfg();
        c.races = 3;
        assert!(c.validate(&r).unwrap_err().to_string().contains("even"));
        c.races = 0;
        assert!(c.validate(&r).is_err());
        let c = RunConfig::tournament(entries_from_list("random").unwrap(), 2, 0);
        assert!(
            c.validate(&r)
                .unwrap_err()
                .to_string()
                .contains("at least two")
        );
        let c = RunConfig::tournament(entries_from_list("random,random").unwrap(), 2, 0);
        assert!(c.validate(&r).unwrap_err().to_string().contains("twice"));
        let c = RunConfig::tournament(entries_from_list("random,bogus").unwrap(), 2, 0);
        assert!(
            c.validate(&r)
                .unwrap_err()
                .to_string()
                .contains("valid agents")
        );
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mcr-h-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn identical_across_thread_counts_and_resumable() {
        let r = Registry::builtin();
        let c = cfg();
        let run_with = |threads: usize, dir: &Path| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| execute(&c, dir, &r, false).unwrap())
        };
        let (d1, d2, d3) = (tmp("t1"), tmp("t2"), tmp("t3"));
        run_with(1, &d1);
        run_with(2, &d2);
        let a = std::fs::read(d1.join(RACES_CSV)).unwrap();
        assert_eq!(a, std::fs::read(d2.join(RACES_CSV)).unwrap());
        let text = String::from_utf8(a.clone()).unwrap();
        assert_eq!(text.lines().count(), 1 + 12 * 2);

        // Interrupted run: the last 3 races missing and a torn line at the end.
        std::fs::create_dir_all(&d3).unwrap();
        std::fs::copy(d1.join(MANIFEST), d3.join(MANIFEST)).unwrap();
        let keep: Vec<&str> = text.lines().take(1 + 9 * 2 + 1).collect();
        std::fs::write(
            d3.join(RACES_CSV),
            format!("{}\n9,2,1,0,12", keep.join("\n")),
        )
        .unwrap();
        let out = run_with(2, &d3);
        assert_eq!(out.races_run, 3);
        assert_eq!(std::fs::read(d3.join(RACES_CSV)).unwrap(), a);
        // A complete run resumes to nothing.
        assert_eq!(run_with(2, &d3).races_run, 0);

        // A different config in the same directory is refused and nothing changes.
        let mut other = c.clone();
        other.seed = 12;
        let err = execute(&other, &d3, &r, false).unwrap_err().to_string();
        assert!(err.contains("different run"), "{err}");
        assert_eq!(std::fs::read(d3.join(RACES_CSV)).unwrap(), a);
        for d in [d1, d2, d3] {
            std::fs::remove_dir_all(d).unwrap();
        }
    }

    #[test]
    fn foreign_directory_is_refused() {
        let d = tmp("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let err = execute(&cfg(), &d, &Registry::builtin(), false)
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a run"), "{err}");
        assert_eq!(
            std::fs::read_to_string(d.join("notes.txt")).unwrap(),
            "mine"
        );
        std::fs::remove_dir_all(d).unwrap();
    }
}
