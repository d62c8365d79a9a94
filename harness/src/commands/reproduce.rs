//! `harness reproduce --preset smoke|quick|paper --out DIR [--seed S] [--plan | --unit ID | --phase K]`:
//! the paper's experiment end to end (protocol.md). Without `--unit` every unit runs here in order;
//! `--plan` lists the units (one id per line, with its phase) for a scheduler; `--unit ID` runs one
//! (what each Slurm array task does, see scripts/slurm/reproduce.sh). Every unit resumes where an
//! interrupted run stopped and skips finished work, so rerunning the same command is always safe.

use crate::reproduce::{self, ReproduceConfig, Unit};
use anyhow::{Result, bail};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// smoke (minutes), quick (an hour or so on 2 cores) or paper (the protocol's numbers).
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
    for (i, u) in selected.iter().enumerate() {
        eprintln!(
            "[{}/{}] {} ({:.0} s)",
            i + 1,
            selected.len(),
            u.id(),
            t0.elapsed().as_secs_f64()
        );
        reproduce::run_unit(&out, &cfg, u, &registry, a.log)?;
    }
    eprintln!(
        "reproduce: done in {:.0} s; figures and CSVs under {}",
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}
