//! Running a run directory's races on the rayon pool, appending each finished race to the raw CSV.

use super::raw_csv::{self, csv_bytes, read_complete};
use super::{Job, RunConfig, open_run_dir};
use crate::progress::Progress;
use crate::race;
use anyhow::{Context, Result, ensure};
use baselines::{AgentSpec, Registry};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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

/// Runs (or resumes) the races of `cfg` as `schedule` lays them out (in race order:
/// `tournament::jobs`, `eval::jobs`) into `dir`, in parallel on the current rayon pool, then writes
/// the sorted raw CSV. Builds no summaries: callers run `report::rebuild_run` after it.
pub fn execute(
    cfg: &RunConfig,
    schedule: fn(&RunConfig) -> Vec<Job>,
    dir: &Path,
    registry: &Registry,
    progress: bool,
) -> Result<RunOutcome> {
    cfg.validate(registry)?;
    let all = schedule(cfg);
    // Nothing is written into a directory of something else, not even the lock.
    foundation::files::ensure_ours(dir, super::MANIFEST, "run", &[])?;
    let _lock = foundation::files::DirLock::acquire(dir)?;
    open_run_dir(dir, cfg)?;
    let header = raw_csv::header(cfg.kind);
    let path = dir.join(raw_csv::file_name(cfg.kind));
    let cars_per_race = all.first().map(|j| j.cars.len()).unwrap_or(1);
    let mut done = if path.exists() {
        read_complete(&path, header, cars_per_race)?
    } else {
        BTreeMap::new()
    };
    done.retain(|race, _| *race < all.len());
    // Start the append log from exactly the complete races (drops any torn tail).
    let header_line = csv_bytes::<()>(Some(header), &[])?;
    let log_of = |done: &BTreeMap<usize, Vec<u8>>| -> Vec<u8> {
        let mut bytes = header_line.clone();
        done.values().for_each(|b| bytes.extend_from_slice(b));
        bytes
    };
    foundation::files::write_atomic(&path, &log_of(&done))?;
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
    let new: Vec<(usize, Vec<u8>)> = pending
        .par_iter()
        .map(|job| -> Result<(usize, Vec<u8>)> {
            crate::interrupt::check()?;
            let agents: Vec<(String, AgentSpec)> = job
                .cars
                .iter()
                .map(|&i| (cfg.agents[i].label.clone(), cfg.agents[i].spec.clone()))
                .collect();
            let result =
                race::run_race(registry, &agents, &job.setup, None).with_context(|| {
                    format!("race {} (track seed {})", job.race, job.setup.track_seed)
                })?;
            let bytes = raw_csv::race_bytes(cfg, job, &result)?;
            {
                let mut f = log.lock().expect("log lock");
                f.write_all(&bytes)
                    .with_context(|| format!("appending to {}", path.display()))?;
                f.flush()?;
            }
            bar.inc();
            Ok((job.race, bytes))
        })
        .collect::<Result<_>>()?;
    bar.finish();
    let seconds = start.elapsed().as_secs_f64();
    drop(log);
    let races_run = new.len();
    done.extend(new);
    ensure!(
        done.len() == all.len(),
        "internal: {} of {} races recorded",
        done.len(),
        all.len()
    );
    foundation::files::write_atomic(&path, &log_of(&done))?;
    Ok(RunOutcome {
        dir: dir.to_path_buf(),
        races_total: all.len(),
        races_run,
        seconds,
    })
}
