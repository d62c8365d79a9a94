//! A race's replay file (`docs/protocol.md#replays`): the track once, then per step each car's
//! pose, score and tiles, compact enough to embed in a results page (a 1000-step two-car race is a
//! few tens of kB) and exact where it matters: each car's final protocol score is stored as the
//! race computed it, so a replay rerun from the race's seeds and agents can be held against the
//! recorded rewards.
//!
//! Per-step values are integers in fixed units (positions and the track in 1/100 of the env's
//! units, angles in milliradians, scores in tenths), delta-coded along the race: each array holds
//! its first value, then the change at every step. The page sums them back.

use crate::race::{FrameSink, RaceResult};
use crate::run_dir::{self, Job, RunConfig};
use anyhow::{Context, Result, ensure};
use env::MultiCarRacing;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The format tag of a replay file; a reader refuses any other.
pub const FORMAT: &str = "mcr-replay-1";

/// One car of a replay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayCar {
    pub agent: String,
    /// The car's colour as the env draws it (RGB in [0, 1]).
    pub color: [f64; 3],
    pub start_slot: usize,
    /// Hull position (1/100 units), delta-coded.
    pub x: Vec<i64>,
    pub y: Vec<i64>,
    /// Hull angle (mrad), delta-coded; the car faces (−sin a, cos a).
    pub angle: Vec<i64>,
    /// The protocol score so far (tenths), delta-coded.
    pub score: Vec<i64>,
    /// Tiles visited so far, delta-coded.
    pub tiles: Vec<i64>,
    /// The race's own final score of the car, exactly.
    pub final_score: f64,
}

/// A race's replay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Replay {
    pub format: String,
    pub track_seed: u64,
    pub direction: env::Direction,
    /// Frames recorded: the start and one per step.
    pub frames: usize,
    pub playfield: f64,
    /// Road tiles as quads (1/100 units, four x, y pairs each), in render order.
    pub tiles: Vec<[i64; 8]>,
    /// Each tile's grey level (the env's 0.40 / 0.41 / 0.42).
    pub tile_shade: Vec<f64>,
    /// Kerb quads (1/100 units) and their colours.
    pub kerbs: Vec<([i64; 8], [f64; 3])>,
    /// The car's drawn shape in its own frame (env units): the hull's polygons and the four
    /// wheels' centres with their half extents.
    pub hull: Vec<Vec<[f64; 2]>>,
    pub wheels: Vec<[f64; 2]>,
    pub wheel_half: [f64; 2],
    pub cars: Vec<ReplayCar>,
    /// Car index of the winner; None for a draw.
    pub winner: Option<usize>,
}

fn q(v: f64, per_unit: f64) -> i64 {
    (v * per_unit).round() as i64
}

fn quad(qd: &env::track::Quad) -> [i64; 8] {
    let mut out = [0; 8];
    for (k, p) in qd.iter().enumerate() {
        out[2 * k] = q(p[0], 100.0);
        out[2 * k + 1] = q(p[1], 100.0);
    }
    out
}

/// Collects a replay from a race's frames ([`FrameSink`]): call [`ReplayRecorder::finish`] with
/// the race's result.
pub struct ReplayRecorder {
    labels: Vec<String>,
    replay: Option<Replay>,
    /// The last absolute value of each car's series (x, y, angle, score, tiles).
    last: Vec<[i64; 5]>,
}

impl ReplayRecorder {
    pub fn new(labels: Vec<String>) -> Self {
        Self {
            labels,
            replay: None,
            last: vec![],
        }
    }

    /// The replay of the recorded race, its final scores and winner taken from `result`.
    pub fn finish(self, result: &RaceResult) -> Result<Replay> {
        let mut r = self
            .replay
            .context("no frame was recorded: the race never reset")?;
        ensure!(
            r.cars.len() == result.cars.len(),
            "the replay has {} cars, the result {}",
            r.cars.len(),
            result.cars.len()
        );
        for (c, res) in r.cars.iter_mut().zip(&result.cars) {
            c.final_score = res.total_reward;
        }
        r.winner = result.winner;
        r.track_seed = result.track_seed;
        Ok(r)
    }

    fn first(&mut self, env: &MultiCarRacing) {
        let track = env.track();
        let st = env.state();
        let hull = env::car::HULL_POLYS.iter().map(|p| p.to_vec()).collect();
        let wheels = env::car::WHEEL_POS.to_vec();
        self.replay = Some(Replay {
            format: FORMAT.into(),
            track_seed: 0,
            direction: st.direction,
            frames: 0,
            playfield: env::track::PLAYFIELD,
            tiles: track.tiles.iter().map(quad).collect(),
            tile_shade: (0..track.n_tiles())
                .map(env::Track::tile_base_color)
                .collect(),
            kerbs: track
                .kerbs
                .iter()
                .map(|k| (quad(&k.quad), k.color))
                .collect(),
            hull,
            wheels,
            wheel_half: env::car::WHEEL_HALF,
            cars: st
                .cars
                .iter()
                .enumerate()
                .map(|(i, c)| ReplayCar {
                    agent: self.labels.get(i).cloned().unwrap_or_default(),
                    color: c.color,
                    start_slot: c.start_slot,
                    x: vec![],
                    y: vec![],
                    angle: vec![],
                    score: vec![],
                    tiles: vec![],
                    final_score: 0.0,
                })
                .collect(),
            winner: None,
        });
        self.last = vec![[0; 5]; st.cars.len()];
    }
}

impl FrameSink for ReplayRecorder {
    fn frame(&mut self, env: &MultiCarRacing) -> Result<()> {
        if self.replay.is_none() {
            self.first(env);
        }
        let st = env.state();
        let r = self.replay.as_mut().expect("set above");
        for (i, c) in st.cars.iter().enumerate() {
            let now = [
                q(c.position[0], 100.0),
                q(c.position[1], 100.0),
                q(c.angle, 1000.0),
                q(c.returns, 10.0),
                c.tiles_visited as i64,
            ];
            let car = &mut r.cars[i];
            let last = &mut self.last[i];
            for (k, series) in [
                &mut car.x,
                &mut car.y,
                &mut car.angle,
                &mut car.score,
                &mut car.tiles,
            ]
            .into_iter()
            .enumerate()
            {
                series.push(now[k] - last[k]);
                last[k] = now[k];
            }
        }
        r.frames += 1;
        Ok(())
    }
}

impl Replay {
    /// Writes the replay as JSON (atomically).
    pub fn write(&self, path: &Path) -> Result<()> {
        foundation::files::write_atomic(path, serde_json::to_string(self)?.as_bytes())
    }

    /// Reads a replay file, refusing another format.
    pub fn read(path: &Path) -> Result<Replay> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the replay {}", path.display()))?;
        let r: Replay = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a replay file", path.display()))?;
        ensure!(
            r.format == FORMAT,
            "{}: replay format {:?}, this harness reads {FORMAT:?}",
            path.display(),
            r.format
        );
        Ok(r)
    }

    /// A car's series summed back to absolute values at every frame.
    pub fn absolute(series: &[i64]) -> Vec<i64> {
        series
            .iter()
            .scan(0, |acc, d| {
                *acc += d;
                Some(*acc)
            })
            .collect()
    }

    /// Whether this replay is of the race `result` records: the same cars, agents and final scores
    /// to the last bit, and the same winner. The error says where they part.
    pub fn check_against(&self, result: &RaceResult) -> Result<()> {
        ensure!(
            self.cars.len() == result.cars.len(),
            "the replay has {} cars, the race {}",
            self.cars.len(),
            result.cars.len()
        );
        for (i, (c, r)) in self.cars.iter().zip(&result.cars).enumerate() {
            ensure!(
                c.agent == r.agent,
                "car {i}: the replay's agent is {:?}, the race's {:?}",
                c.agent,
                r.agent
            );
            ensure!(
                c.final_score.to_bits() == r.total_reward.to_bits(),
                "car {i} ({}): the replay's final score is {}, the race's {}",
                c.agent,
                c.final_score,
                r.total_reward
            );
        }
        ensure!(
            self.winner == result.winner,
            "the replay's winner is {:?}, the race's {:?}",
            self.winner,
            result.winner
        );
        Ok(())
    }
}

/// Reruns race `race` of the run directory `dir` (config `cfg`, races laid out as `jobs`: a
/// tournament's or a single-agent run's) from its own seeds and agents, and returns its replay once
/// the rerun's rows equal the recorded ones to the last digit (races are deterministic; a
/// difference is an error that shows both).
pub fn of_run(
    dir: &Path,
    cfg: &RunConfig,
    jobs: &[Job],
    race: usize,
    registry: &baselines::Registry,
) -> Result<Replay> {
    let job = jobs.get(race).with_context(|| {
        format!(
            "{}: no race {race}; its races are 0..{}",
            dir.display(),
            jobs.len()
        )
    })?;
    let csv = dir.join(run_dir::file_name(cfg.kind));
    let recorded = run_dir::read_complete(&csv, run_dir::header(cfg.kind), job.cars.len())?;
    let want = recorded.get(&race).with_context(|| {
        format!(
            "{}: race {race} has not been run yet (rerun the run's command first)",
            csv.display()
        )
    })?;
    let agents: Vec<(String, baselines::AgentSpec)> = job
        .cars
        .iter()
        .map(|&i| (cfg.agents[i].label.clone(), cfg.agents[i].spec.clone()))
        .collect();
    let mut rec = ReplayRecorder::new(agents.iter().map(|(l, _)| l.clone()).collect());
    let result = crate::race::run_race(registry, &agents, &job.setup, Some(&mut rec))?;
    let got = run_dir::race_bytes(cfg, job, &result)?;
    ensure!(
        &got == want,
        "{}: race {race} rerun differs from the recorded one (recorded {:?}, rerun {:?}); the run was made by another version or machine",
        csv.display(),
        String::from_utf8_lossy(want),
        String::from_utf8_lossy(&got)
    );
    rec.finish(&result)
}

/// Where a run keeps the replay of race `race`.
pub fn path_in(dir: &Path, race: usize) -> PathBuf {
    dir.join("replays").join(format!("race-{race:05}.json"))
}

/// Writes the replay of the first race of every pairing of a finished tournament in `dir`
/// (rerun, so the races themselves ran without recording), skipping those already written.
pub fn first_of_pairings(
    dir: &Path,
    cfg: &RunConfig,
    jobs: &[Job],
    registry: &baselines::Registry,
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for job in jobs.iter().filter(|j| j.race_in_pairing == 0) {
        let p = path_in(dir, job.race);
        if p.is_file() {
            continue;
        }
        let replay = of_run(dir, cfg, jobs, job.race, registry)?;
        std::fs::create_dir_all(p.parent().expect("replays/ has a parent"))
            .with_context(|| format!("creating {}", dir.join("replays").display()))?;
        replay.write(&p)?;
        written.push(p);
    }
    Ok(written)
}

/// A recorded race of a tournament directory, as a results page lists it.
pub struct RecordedRace {
    pub race: usize,
    pub track_seed: String,
    /// Each car's agent label and score, in car order.
    pub agents: Vec<String>,
    pub scores: Vec<f64>,
    pub winner: String,
    /// Its replay, where `DIR/replays/` holds one.
    pub replay: Option<Replay>,
}

/// Every recorded race of the tournament run in `dir`, in race order, with its replay if written.
pub fn recorded_races(dir: &Path) -> Result<Vec<RecordedRace>> {
    let csv = dir.join(run_dir::RACES_CSV);
    let by_race = run_dir::read_complete_rows::<run_dir::RaceRow>(&csv, 2)?;
    let mut out = Vec::new();
    for (race, cars) in by_race {
        let p = path_in(dir, race);
        out.push(RecordedRace {
            race,
            track_seed: cars[0].track_seed.to_string(),
            agents: cars.iter().map(|c| c.agent.clone()).collect(),
            scores: cars.iter().map(|c| c.score).collect(),
            winner: cars[0].winner.clone(),
            replay: if p.is_file() {
                Some(Replay::read(&p)?)
            } else {
                None
            },
        });
    }
    Ok(out)
}

/// Two frame sinks fed the same frames (a GIF and a replay of one race).
pub struct Both<'a>(pub &'a mut dyn FrameSink, pub &'a mut dyn FrameSink);

impl FrameSink for Both<'_> {
    fn frame(&mut self, env: &MultiCarRacing) -> Result<()> {
        self.0.frame(env)?;
        self.1.frame(env)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::race::{DirectionChoice, RaceSetup, StartChoice, run_race};

    /// A replay is of its race exactly (final scores to the bit, the same winner), its series sum
    /// back to the env's own values, and a 1000-step two-car race stays well under 100 kB.
    #[test]
    fn a_replay_is_its_race_and_is_small() {
        let reg = baselines::Registry::builtin();
        // Neither car finishes a lap at these speeds, so the race runs its whole 1000 steps.
        let agents: Vec<(String, baselines::AgentSpec)> = ["pure-pursuit:speed=20", "random"]
            .iter()
            .map(|s| (s.to_string(), reg.check(s).unwrap()))
            .collect();
        let setup = RaceSetup {
            track_seed: 4,
            direction: DirectionChoice::Ccw,
            start_order: StartChoice::Identity,
            agent_seeds: vec![1, 2],
            max_steps: 1000,
        };
        let mut rec = ReplayRecorder::new(vec!["pure-pursuit:speed=20".into(), "random".into()]);
        let result = run_race(&reg, &agents, &setup, Some(&mut rec)).unwrap();
        assert_eq!(result.steps, 1000, "a 1000-step race");
        let replay = rec.finish(&result).unwrap();
        replay.check_against(&result).unwrap();
        assert_eq!(
            replay.frames,
            result.steps as usize + 1,
            "the start and every step"
        );
        for (c, r) in replay.cars.iter().zip(&result.cars) {
            assert_eq!(*Replay::absolute(&c.tiles).last().unwrap(), r.tiles as i64);
            let score = *Replay::absolute(&c.score).last().unwrap() as f64 / 10.0;
            assert!(
                (score - r.total_reward).abs() <= 0.05,
                "{score} vs {}",
                r.total_reward
            );
        }
        let dir = std::env::temp_dir().join(format!("mcr-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("race.json");
        replay.write(&p).unwrap();
        let size = std::fs::metadata(&p).unwrap().len();
        assert!(size < 100_000, "{size} bytes for a 1000-step two-car race");
        assert_eq!(Replay::read(&p).unwrap(), replay);
        let mut other = result.clone();
        other.cars[1].total_reward += 1e-9;
        let e = replay.check_against(&other).unwrap_err().to_string();
        assert!(e.contains("car 1 (random)"), "{e}");
        std::fs::write(
            &p,
            serde_json::to_string(&Replay {
                format: "x".into(),
                ..replay
            })
            .unwrap(),
        )
        .unwrap();
        assert!(
            Replay::read(&p)
                .unwrap_err()
                .to_string()
                .contains("replay format")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
