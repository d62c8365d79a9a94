//! `harness reproduce --preset smoke|quick|paper --out DIR [--seed S] [--plan | --unit ID | --phase K]`:
//! the paper's experiment end to end (docs/protocol.md). Without `--unit` every unit runs here in
//! order; `--plan` lists the units (one id per line, with its phase) for a scheduler; `--unit ID`
//! runs one (what each Slurm array task does, see scripts/slurm/reproduce.sh). Every unit resumes
//! where an interrupted run stopped and skips finished work, so rerunning the same command is
//! always safe.

use crate::reproduce::{self, ReproduceConfig, Unit};
use anyhow::{Result, bail};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// smoke (seconds), quick (3 methods × 3 seeds that learn; 80–120 min of training and 9 of
    /// 1000-step evaluations on 2 cores, measured) or paper (the protocol's numbers).
    #[arg(long, default_value = "smoke")]
    pub preset: String,
    /// Master seed: every unit's seeds derive from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The experiment directory (required except with --plan).
    #[arg(long, required_unless_present = "plan")]
    pub out: Option<PathBuf>,
    /// Print the units (`PHASE ID` per line) and exit.
    #[arg(long, conflicts_with_all = ["unit", "phase"])]
    pub plan: bool,
    /// Run only this unit (e.g. train:dlc:s0, tournament:s1:50, single:joint:s0:100, report).
    #[arg(long, conflicts_with = "phase")]
    pub unit: Option<String>,
    /// Run only the units of this phase (0 train, 1 tournaments and single-agent runs, 2 report).
    #[arg(long)]
    pub phase: Option<u8>,
    /// One log line per step of progress instead of progress bars.
    #[arg(long)]
    pub log: bool,
    /// Training units run this many at a time, each on its own pool of cores/N threads. A train step
    /// splits its batch into two shards that run on two threads (config `grad_shards`), so one job
    /// on 2 cores already keeps both busy during training. Results do not depend on N.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub jobs: u16,
}

pub fn run(a: Args) -> Result<()> {
    let cfg = ReproduceConfig::preset(&a.preset, a.seed)?;
    let units = reproduce::plan(&cfg);
    if a.plan {
        for u in &units {
            println!("{} {}", u.phase(), u.id());
        }
        return Ok(());
    }
    let out = a.out.clone().expect("clap requires --out without --plan");
    reproduce::open(&out, &cfg)?;
    let registry = crate::race::default_registry();
    let selected: Vec<Unit> = match (&a.unit, a.phase) {
        (Some(id), _) => {
            let u = Unit::parse(id)?;
            if !units.contains(&u) {
                bail!(
                    "unit {id} is not part of the {} preset's plan (see --plan)",
                    cfg.preset
                );
            }
            vec![u]
        }
        (None, Some(p)) if p <= 2 => units.into_iter().filter(|u| u.phase() == p).collect(),
        (None, Some(p)) => bail!("--phase must be 0, 1 or 2, got {p}"),
        (None, None) => units,
    };
    eprintln!(
        "reproduce [{}]: {} unit(s) in {} ({} seeds × 3 methods × {} races; stages {:?})",
        cfg.preset,
        selected.len(),
        out.display(),
        cfg.seeds,
        cfg.train.races,
        cfg.stages()
    );
    let t0 = std::time::Instant::now();
    let jobs = a.jobs as usize;
    let total = selected.len();
    let announce = |i: usize, u: &Unit| {
        eprintln!(
            "[{}/{}] {} ({:.0} s)",
            i + 1,
            total,
            u.id(),
            t0.elapsed().as_secs_f64()
        );
    };
    let mut i = 0;
    while i < total {
        // Consecutive training units run `jobs` at a time; everything else one by one (tournaments
        // and single-agent runs already spread their races over every core).
        let batch = if jobs > 1 && selected[i].phase() == 0 {
            selected[i..].iter().take_while(|u| u.phase() == 0).count()
        } else {
            1
        };
        if batch == 1 {
            announce(i, &selected[i]);
            reproduce::run_unit(&out, &cfg, &selected[i], &registry, a.log)?;
        } else {
            run_parallel(
                &out,
                &cfg,
                &selected[i..i + batch],
                i,
                jobs,
                a.log,
                &announce,
            )?;
        }
        i += batch;
    }
    eprintln!(
        "reproduce: done in {:.0} s; figures and CSVs under {}",
        t0.elapsed().as_secs_f64(),
        out.display()
    );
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
                let registry = crate::race::default_registry();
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
                    if let Err(e) =
                        pool.install(|| reproduce::run_unit(out, cfg, u, &registry, log))
                    {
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
