//! `harness reproduce --preset smoke|quick|long|paper --out DIR [--seed S] [--plan | --unit ID | --phase K]`:
//! the paper's experiment end to end (docs/protocol.md). Without `--unit` every unit runs here in
//! order; `--plan` lists the units (one id per line, with its phase) for a scheduler; `--unit ID`
//! runs one (what each Slurm array task does, see scripts/slurm/reproduce.sh). Every unit resumes
//! where an interrupted run stopped and skips finished work, so rerunning the same command is
//! always safe.

use anyhow::{Result, bail};
use experiments::reproduce::{self, ReproduceConfig, Unit};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// smoke (seconds), quick (3 methods × 3 seeds that learn; 80–120 min of training and 11 of
    /// 1000-step evaluations on 2 cores, measured), long (the protocol's 500 races × 5 seeds and
    /// 100-race round robins at quick's size; about a day on 2 cores (a dlc training 2 h), measured in
    /// docs/experiments.md#the-long-run) or paper (the protocol's numbers).
    #[arg(long, value_enum, default_value_t = dlc::Preset::Smoke)]
    pub preset: dlc::Preset,
    /// Master seed: every unit's seeds derive from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The experiment directory (required except with --plan).
    #[arg(long, required_unless_present = "plan")]
    pub out: Option<PathBuf>,
    /// Print the units (`PHASE ID` per line) and exit.
    #[arg(long, conflicts_with_all = ["unit", "phase"])]
    pub plan: bool,
    /// Run only this unit (e.g. train:dlc:s0, tournament:s1:50, single:joint:s0:100,
    /// references:s0:50, references:s0, report).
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
    /// The device the trainings run on: cpu, or wgpu (burn's GPU backend, in a build with
    /// `--features gpu`; docs/dlc.md#devices). Evaluations act on the CPU either way.
    #[arg(long, value_enum, default_value_t = dlc::config::Device::Cpu)]
    pub device: dlc::config::Device,
}

pub fn run(a: Args) -> Result<()> {
    let device = a.device;
    let mut cfg = ReproduceConfig::preset(a.preset.name(), a.seed)?;
    cfg.train = cfg.train.on_device(device);
    let units = reproduce::plan(&cfg);
    if a.plan {
        for u in &units {
            println!("{} {}", u.phase(), u.id());
        }
        return Ok(());
    }
    let out = a.out.clone().expect("clap requires --out without --plan");
    // A device this build cannot run is an error before anything is written.
    dlc::device(device)?;
    reproduce::open(&out, &cfg)?;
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
    reproduce::run_units(&out, &cfg, &selected, jobs, a.log, &announce)?;
    eprintln!(
        "reproduce: done in {:.0} s; figures and CSVs under {}",
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    let page = out.join("index.html");
    if selected.iter().any(|u| u.id() == "report") && page.is_file() {
        eprintln!("results page: {}", page.display());
    }
    Ok(())
}
