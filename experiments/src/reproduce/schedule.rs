//! The order units run in: consecutive trainings `--jobs` at a time, everything else one by one.

use super::ReproduceConfig;
use super::run::run_unit;
use super::unit::Unit;
use anyhow::Result;
use std::path::Path;

/// Runs `units` in order: consecutive training units `jobs` at a time, everything else one by one
/// (tournaments and single-agent runs already spread their races over every core). `announce(i,
/// unit)` is called as unit i starts.
pub fn run_units(
    out: &Path,
    cfg: &ReproduceConfig,
    units: &[Unit],
    jobs: usize,
    log: bool,
    announce: &(dyn Fn(usize, &Unit) + Sync),
) -> Result<()> {
    let registry = arena::race::default_registry();
    let mut i = 0;
    while i < units.len() {
        let batch = if jobs > 1 && units[i].phase() == 0 {
            units[i..].iter().take_while(|u| u.phase() == 0).count()
        } else {
            1
        };
        if batch == 1 {
            announce(i, &units[i]);
            run_unit(out, cfg, &units[i], &registry, log)?;
        } else {
            run_parallel(out, cfg, &units[i..i + batch], i, jobs, log, announce)?;
        }
        i += batch;
    }
    Ok(())
}

/// Runs `units` on `jobs` worker threads, each with its own rayon pool of cores/jobs threads (burn's
/// and the env's parallel loops then stay inside that pool). The first error stops new units from
/// starting and is returned once the running ones finish; finished units are never redone.
fn run_parallel(
    out: &std::path::Path,
    cfg: &ReproduceConfig,
    units: &[Unit],
    first: usize,
    jobs: usize,
    log: bool,
    announce: &(dyn Fn(usize, &Unit) + Sync),
) -> Result<()> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs).max(1);
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(units.len()) {
            scope.spawn(|| {
                let registry = arena::race::default_registry();
                let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                    Ok(p) => p,
                    Err(e) => {
                        failure.lock().unwrap().get_or_insert(e.into());
                        return;
                    }
                };
                loop {
                    if failure.lock().unwrap().is_some() {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(u) = units.get(k) else { return };
                    announce(first + k, u);
                    if let Err(e) = pool.install(|| run_unit(out, cfg, u, &registry, log)) {
                        failure.lock().unwrap().get_or_insert(e);
                        return;
                    }
                }
            });
        }
    });
    match failure.into_inner().unwrap() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
