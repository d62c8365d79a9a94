//! `harness reproduce`: the paper's experiment (docs/protocol.md) as a list of independent units —
//! train(method, seed), tournament(seed, stage), single(method, seed, stage), references(seed),
//! references(seed, stage), report — each writing its
//! own run directory, each resumable, each runnable anywhere (`--unit ID`, e.g. as a Slurm array task:
//! `scripts/slurm/reproduce.sh`) in any order once its inputs exist.
//!
//! Layout of a reproduce directory:
//! `reproduce.json` (preset and full config) · `train/<method>-s<k>/` (dlc training runs) ·
//! `tournament/s<k>/stage-<N>/` · `single/<method>/s<k>/stage-<N>/` · `references/s<k>/` (the
//! scripted references' levels) · `references/s<k>/stage-<N>/` (the references against that
//! stage's checkpoints) · the report's figures and CSVs at the root.

use crate::report;
use anyhow::{Context, Result, bail};
use arena::run_dir::RunConfig;
use arena::{eval, tournament};
use baselines::Registry;
use baselines::{AgentSpec, LabeledSpec};
use dlc::config::{DlcConfig, Method};
use foundation::seeds;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The experiment's scale (docs/protocol.md#presets). `paper` is the protocol exactly; smaller
/// presets keep the pipeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceConfig {
    pub preset: String,
    pub master_seed: u64,
    /// Replicates (random seeds) per method (paper 5).
    pub seeds: u64,
    /// Races per pairing of a tournament (paper 100: 50 tracks × 2 start orders).
    pub races_per_pairing: usize,
    /// Single-agent races per (method, seed, stage) (paper 10).
    pub single_races: usize,
    /// Env steps per evaluation race (paper 1000).
    pub max_steps: u32,
    /// The training config of each method (seed filled per replicate).
    pub train: DlcConfig,
}

impl ReproduceConfig {
    pub fn preset(name: &str, master_seed: u64) -> Result<Self> {
        let (seeds, races_per_pairing, single_races, max_steps) = match name {
            "paper" => (5, 100, 10, 1000),
            // `quick` races the protocol's 1000 steps: shorter races end before a trained car is
            // far from the start and hide the methods' differences
            // (docs/experiments.md#quick-evaluation-races). 20 races per pairing (10 tracks, both
            // start orders) and 10 single-agent races keep the evaluations to minutes.
            "quick" => (3, 20, 10, 1000),
            // `paper`'s protocol (500 races, 5 seeds, 100-race round robins) at `quick`'s size.
            "long" => (5, 100, 10, 1000),
            "smoke" => (2, 2, 2, 120),
            other => bail!("unknown preset `{other}`; presets are: paper, long, quick, smoke"),
        };
        let train = DlcConfig::preset(name, Method::Dlc, 0)?;
        Ok(ReproduceConfig {
            preset: name.into(),
            master_seed,
            seeds,
            races_per_pairing,
            single_races,
            max_steps,
            train,
        })
    }

    /// Training stages at which checkpoints are evaluated (`paper`: 0, 50, …, 500;
    /// docs/protocol.md#stages).
    pub fn stages(&self) -> Vec<usize> {
        let every = self.train.checkpoint_every.max(1);
        (0..=self.train.races).step_by(every).collect()
    }

    pub fn train_config(&self, method: Method, replicate: u64) -> DlcConfig {
        DlcConfig {
            method,
            seed: seeds::training(self.master_seed, replicate),
            ..self.train.clone()
        }
    }
}

/// One unit of work.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Unit {
    Train {
        method: Method,
        replicate: u64,
    },
    Tournament {
        replicate: u64,
        stage: usize,
    },
    Single {
        method: Method,
        replicate: u64,
        stage: usize,
    },
    /// `racer` and `random` on the seed's tracks: the dashed reference levels of panels C and D.
    References {
        replicate: u64,
    },
    /// `racer` and `random` each against the three checkpoints of a stage, on the stage
    /// tournament's tracks: the dashed levels of panels A and B.
    StageReferences {
        replicate: u64,
        stage: usize,
    },
    Report,
}

pub use crate::report::REFERENCES;

impl Unit {
    /// The unit's id as `--unit` takes it: `train:dlc:s0`, `tournament:s0:50`, `single:joint:s1:100`, `report`.
    pub fn id(&self) -> String {
        match self {
            Unit::Train { method, replicate } => format!("train:{}:s{replicate}", method.name()),
            Unit::Tournament { replicate, stage } => format!("tournament:s{replicate}:{stage}"),
            Unit::Single {
                method,
                replicate,
                stage,
            } => format!("single:{}:s{replicate}:{stage}", method.name()),
            Unit::References { replicate } => format!("references:s{replicate}"),
            Unit::StageReferences { replicate, stage } => {
                format!("references:s{replicate}:{stage}")
            }
            Unit::Report => "report".into(),
        }
    }

    pub fn parse(id: &str) -> Result<Unit> {
        let bad = || {
            anyhow::anyhow!(
                "unit `{id}` is not of the form train:METHOD:sK, tournament:sK:STAGE, single:METHOD:sK:STAGE, references:sK, references:sK:STAGE or report"
            )
        };
        let rep = |s: &str| {
            s.strip_prefix('s')
                .and_then(|k| k.parse::<u64>().ok())
                .ok_or_else(bad)
        };
        let method = |s: &str| Method::parse(s).map_err(|e| anyhow::anyhow!("unit `{id}`: {e}"));
        let parts: Vec<&str> = id.split(':').collect();
        Ok(match parts.as_slice() {
            ["train", m, k] => Unit::Train {
                method: method(m)?,
                replicate: rep(k)?,
            },
            ["tournament", k, st] => Unit::Tournament {
                replicate: rep(k)?,
                stage: st.parse().map_err(|_| bad())?,
            },
            ["single", m, k, st] => Unit::Single {
                method: method(m)?,
                replicate: rep(k)?,
                stage: st.parse().map_err(|_| bad())?,
            },
            ["references", k] => Unit::References { replicate: rep(k)? },
            ["references", k, st] => Unit::StageReferences {
                replicate: rep(k)?,
                stage: st.parse().map_err(|_| bad())?,
            },
            ["report"] => Unit::Report,
            _ => return Err(bad()),
        })
    }

    /// Phase for scheduling: 0 train, 1 evaluations (need that seed's training), 2 report.
    pub fn phase(&self) -> u8 {
        match self {
            Unit::Train { .. } => 0,
            Unit::Tournament { .. }
            | Unit::Single { .. }
            | Unit::References { .. }
            | Unit::StageReferences { .. } => 1,
            Unit::Report => 2,
        }
    }
}

/// Every unit of the experiment, in an order that respects dependencies.
pub fn plan(cfg: &ReproduceConfig) -> Vec<Unit> {
    let mut units = Vec::new();
    for replicate in 0..cfg.seeds {
        for method in Method::ALL {
            units.push(Unit::Train { method, replicate });
        }
    }
    for replicate in 0..cfg.seeds {
        for &stage in &cfg.stages() {
            units.push(Unit::Tournament { replicate, stage });
            for method in Method::ALL {
                units.push(Unit::Single {
                    method,
                    replicate,
                    stage,
                });
            }
            units.push(Unit::StageReferences { replicate, stage });
        }
        units.push(Unit::References { replicate });
    }
    units.push(Unit::Report);
    units
}

fn train_dir(root: &Path, method: Method, replicate: u64) -> PathBuf {
    root.join("train")
        .join(format!("{}-s{replicate}", method.name()))
}

/// A method's checkpoint after `stage` training races, as a harness agent labelled by the method.
fn checkpoint_agent(root: &Path, method: Method, replicate: u64, stage: usize) -> LabeledSpec {
    LabeledSpec {
        label: method.name().into(),
        spec: AgentSpec {
            name: "checkpoint".into(),
            arg: Some(format!(
                "{}@{stage}",
                train_dir(root, method, replicate).display()
            )),
        },
    }
}

/// `tournament/s<k>/stage-<N>` or `single/<method>/s<k>/stage-<N>`.
fn stage_dir(base: PathBuf, replicate: u64, stage: usize) -> PathBuf {
    base.join(format!("s{replicate}"))
        .join(format!("stage-{stage:05}"))
}

/// The run directory a unit writes (none for the report).
fn unit_dir(root: &Path, unit: &Unit) -> Option<PathBuf> {
    match unit {
        Unit::Train { method, replicate } => Some(train_dir(root, *method, *replicate)),
        Unit::Tournament { replicate, stage } => {
            Some(stage_dir(root.join("tournament"), *replicate, *stage))
        }
        Unit::Single {
            method,
            replicate,
            stage,
        } => Some(stage_dir(
            root.join("single").join(method.name()),
            *replicate,
            *stage,
        )),
        Unit::References { replicate } => {
            Some(root.join("references").join(format!("s{replicate}")))
        }
        Unit::StageReferences { replicate, stage } => {
            Some(stage_dir(root.join("references"), *replicate, *stage))
        }
        Unit::Report => None,
    }
}

/// The ids of the plan's units that have not started (no run directory): the report of a partly run
/// experiment names them, since a seed that never ran leaves no trace for the report to miss.
pub fn not_started(root: &Path, cfg: &ReproduceConfig) -> Vec<String> {
    plan(cfg)
        .iter()
        .filter(|u| unit_dir(root, u).is_some_and(|d| !d.exists()))
        .map(Unit::id)
        .collect()
}

/// Creates the directory or checks that it holds this same experiment.
pub fn open(root: &Path, cfg: &ReproduceConfig) -> Result<()> {
    let manifest = root.join("reproduce.json");
    if manifest.exists() {
        let old: ReproduceConfig = serde_json::from_slice(&std::fs::read(&manifest)?)
            .with_context(|| format!("{}: not a reproduce manifest", manifest.display()))?;
        if old != *cfg {
            // Same trainings, other evaluations or seed count: say how to keep the hours of
            // training. A training's config is `train` with a seed derived from the master seed.
            let keep = if old.train == cfg.train && old.master_seed == cfg.master_seed {
                format!(
                    ". Its trainings are this experiment's: copy {} into a new --out and rerun \
                     there, and they resume as finished",
                    root.join("train").display()
                )
            } else {
                String::new()
            };
            bail!(
                "{} holds a different experiment (preset {}, master seed {}; it differs in {}); \
                 use another --out or the same settings{keep}",
                root.display(),
                old.preset,
                old.master_seed,
                differing_fields(&old, cfg)
            );
        }
        return Ok(());
    }
    // `slurm/`: scripts/slurm/reproduce.sh makes it for its logs before the first unit runs.
    foundation::files::ensure_ours(root, "reproduce.json", "reproduce experiment", &["slurm"])?;
    std::fs::create_dir_all(root).with_context(|| format!("creating {}", root.display()))?;
    foundation::files::write_atomic(&manifest, serde_json::to_string_pretty(cfg)?.as_bytes())
}

/// Where two experiments' configs differ (`train.races: 60 → 500, …`).
fn differing_fields(a: &ReproduceConfig, b: &ReproduceConfig) -> String {
    let json = |c: &ReproduceConfig| serde_json::to_value(c).expect("a config serialises");
    foundation::files::describe_changes(&json(a), &json(b))
}

fn meta(
    cfg: &ReproduceConfig,
    replicate: u64,
    stage: usize,
) -> std::collections::BTreeMap<String, String> {
    [
        ("preset", cfg.preset.clone()),
        ("replicate", format!("s{replicate}")),
        ("stage", stage.to_string()),
        ("baseline", "individual".into()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// The round robin of a stage's three checkpoints. Paired design: the same tracks for every
/// pairing and stage of a replicate.
fn stage_tournament(root: &Path, cfg: &ReproduceConfig, replicate: u64, stage: usize) -> RunConfig {
    let agents = Method::ALL
        .iter()
        .map(|m| checkpoint_agent(root, *m, replicate, stage))
        .collect();
    let seed = seeds::tournament(cfg.master_seed, replicate);
    let mut rc = RunConfig::tournament(agents, cfg.races_per_pairing, seed);
    rc.max_steps = cfg.max_steps;
    rc.meta = meta(cfg, replicate, stage);
    rc
}

/// The meta of a references unit's runs: no `stage` (they are levels, not points of a curve) and
/// `reference`, which the report reads them by.
fn reference_meta(
    cfg: &ReproduceConfig,
    replicate: u64,
    what: &str,
) -> std::collections::BTreeMap<String, String> {
    [
        ("preset", cfg.preset.clone()),
        ("replicate", format!("s{replicate}")),
        ("reference", what.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// Runs one unit (idempotent: a finished unit is skipped, an interrupted one resumes).
pub fn run_unit(
    root: &Path,
    cfg: &ReproduceConfig,
    unit: &Unit,
    registry: &Registry,
    progress: bool,
) -> Result<()> {
    match unit {
        Unit::Train { method, replicate } => {
            let tc = cfg.train_config(*method, *replicate);
            let out = unit_dir(root, unit).expect("a train unit has a directory");
            let mut opts = dlc::train_loop::TrainOptions::new(&out);
            opts.progress = progress;
            let s = dlc::commands::train_command(&tc, &mut opts)
                .with_context(|| format!("unit {}", unit.id()))?;
            // The evaluations act from the stage weights; the replay and optimiser state go.
            if s.races_done == tc.races {
                dlc::train_loop::prune(&out, &tc).with_context(|| format!("unit {}", unit.id()))?;
            }
            if s.races_run == 0 {
                eprintln!("{}: already done ({} races)", unit.id(), s.races_done);
            } else {
                eprintln!(
                    "{}: {} races, {} env steps, {} train steps",
                    unit.id(),
                    s.races_done,
                    s.env_steps,
                    s.train_steps
                );
            }
        }
        Unit::Tournament { replicate, stage } => {
            let rc = stage_tournament(root, cfg, *replicate, *stage);
            let dir = unit_dir(root, unit).expect("a tournament unit has a directory");
            let o = run_and_summarise(unit, &rc, &dir, registry, progress)?;
            say_if_resumed(unit, &[o]);
        }
        Unit::StageReferences { replicate, stage } => {
            // The stage's tournament with the references added as challengers of its field.
            let mut rc = stage_tournament(root, cfg, *replicate, *stage);
            rc.field = Some(rc.agents.len());
            rc.agents.extend(reference_agents()?);
            rc.meta
                .insert("reference".into(), "against the methods".into());
            let dir = unit_dir(root, unit).expect("a references unit has a directory");
            let o = run_and_summarise(unit, &rc, &dir, registry, progress)?;
            say_if_resumed(unit, &[o]);
        }
        Unit::Single {
            method,
            replicate,
            stage,
        } => {
            let agent = checkpoint_agent(root, *method, *replicate, *stage);
            let seed = seeds::single(cfg.master_seed, *replicate);
            let mut rc = RunConfig::eval(agent, cfg.single_races, seed);
            rc.max_steps = cfg.max_steps;
            rc.meta = meta(cfg, *replicate, *stage);
            let dir = unit_dir(root, unit).expect("a single-agent unit has a directory");
            let o = run_and_summarise(unit, &rc, &dir, registry, progress)?;
            say_if_resumed(unit, &[o]);
        }
        Unit::References { replicate } => {
            // The same tracks as the seed's tournaments and single-agent runs, so the levels are
            // what a scripted driver scores on exactly those tracks.
            let dir = unit_dir(root, unit).expect("a references unit has a directory");
            let mut meta = reference_meta(cfg, *replicate, "round robin");
            let seed = seeds::tournament(cfg.master_seed, *replicate);
            let mut rc = RunConfig::tournament(reference_agents()?, cfg.races_per_pairing, seed);
            rc.max_steps = cfg.max_steps;
            rc.meta = meta.clone();
            let mut outcomes = vec![run_and_summarise(
                unit,
                &rc,
                &dir.join("round-robin"),
                registry,
                progress,
            )?];
            meta.insert("reference".into(), "alone".into());
            for agent in reference_agents()? {
                let seed = seeds::single(cfg.master_seed, *replicate);
                let d = dir.join(&agent.label);
                let mut rc = RunConfig::eval(agent, cfg.single_races, seed);
                rc.max_steps = cfg.max_steps;
                rc.meta = meta.clone();
                outcomes.push(run_and_summarise(unit, &rc, &d, registry, progress)?);
            }
            say_if_resumed(unit, &outcomes);
        }
        Unit::Report => {
            let _lock = foundation::files::DirLock::acquire(root)?;
            // A report killed mid-write left its temp files at the root.
            foundation::files::remove_temp_files(root)?;
            let outcome = report::rebuild(root)?;
            eprintln!(
                "report: {} run(s) summarised, {} file(s) written",
                outcome.runs.len(),
                outcome.files.len()
            );
            for m in &outcome.missing {
                eprintln!("report: missing unit {m}");
            }
            let pending = not_started(root, cfg);
            if !pending.is_empty() {
                eprintln!(
                    "report: {} of the plan's units have not run yet, so the figures cover part of the experiment (listed in missing.txt): {}",
                    pending.len(),
                    pending.join(" ")
                );
                let mut lines = outcome.missing.clone();
                lines.extend(pending.iter().map(|u| format!("{u}: not run yet")));
                foundation::files::write_atomic(
                    &root.join("missing.txt"),
                    (lines.join("\n") + "\n").as_bytes(),
                )?;
            }
        }
    }
    Ok(())
}

/// `REFERENCES` as agents.
fn reference_agents() -> Result<Vec<LabeledSpec>> {
    REFERENCES
        .iter()
        .map(|r| LabeledSpec::parse(r).map_err(anyhow::Error::from))
        .collect()
}

/// Runs (or resumes) one run directory of a unit, tournament or evaluation, and writes its
/// summaries.
fn run_and_summarise(
    unit: &Unit,
    rc: &RunConfig,
    dir: &Path,
    registry: &Registry,
    progress: bool,
) -> Result<arena::run_dir::RunOutcome> {
    let run = match rc.kind {
        arena::run_dir::RunKind::Tournament => tournament::run,
        arena::run_dir::RunKind::Eval => eval::run,
    };
    run(rc, dir, registry, progress)
        .and_then(|o| report::rebuild_run(dir).map(|_| o))
        .with_context(|| format!("unit {}", unit.id()))
}

/// Says so when an evaluation unit found races already done, so a resumed unit does not look like
/// a fresh run (a training unit says it itself).
fn say_if_resumed(unit: &Unit, outcomes: &[arena::run_dir::RunOutcome]) {
    let total: usize = outcomes.iter().map(|o| o.races_total).sum();
    let run: usize = outcomes.iter().map(|o| o.races_run).sum();
    if run == 0 {
        eprintln!("{}: already done ({total} races)", unit.id());
    } else if run < total {
        eprintln!(
            "{}: resumed: {} of {total} races were done, {run} run now",
            unit.id(),
            total - run
        );
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_covers_every_unit_once_and_ids_round_trip() {
        let cfg = ReproduceConfig::preset("paper", 0).unwrap();
        assert_eq!(
            cfg.stages(),
            (0..=500).step_by(50).collect::<Vec<_>>(),
            "protocol: 11 stages"
        );
        let units = plan(&cfg);
        // 3 methods × 5 seeds training; 5 seeds × 11 stages × (1 tournament + 3 single + the
        // references against the stage); one references unit per seed; report.
        assert_eq!(units.len(), 15 + 5 * 11 * 5 + 5 + 1);
        let ids: std::collections::BTreeSet<String> = units.iter().map(Unit::id).collect();
        assert_eq!(ids.len(), units.len());
        for u in &units {
            assert_eq!(&Unit::parse(&u.id()).unwrap(), u);
        }
        // Phases are in order, so running the plan top to bottom respects dependencies.
        assert!(units.windows(2).all(|w| w[0].phase() <= w[1].phase()));
        assert!(
            Unit::parse("train:dreamer:s0")
                .unwrap_err()
                .to_string()
                .contains("dreamer")
        );
        assert!(Unit::parse("tournament:0:5").is_err());
        assert!(
            ReproduceConfig::preset("huge", 0)
                .unwrap_err()
                .to_string()
                .contains("paper, long, quick, smoke")
        );
    }

    #[test]
    fn long_is_the_protocol_at_quicks_size() {
        let long = ReproduceConfig::preset("long", 0).unwrap();
        let paper = ReproduceConfig::preset("paper", 0).unwrap();
        let quick = ReproduceConfig::preset("quick", 0).unwrap();
        assert_eq!(long.stages(), paper.stages());
        assert_eq!(plan(&long).len(), plan(&paper).len());
        assert_eq!(
            (
                long.seeds,
                long.races_per_pairing,
                long.single_races,
                long.max_steps
            ),
            (
                paper.seeds,
                paper.races_per_pairing,
                paper.single_races,
                paper.max_steps
            )
        );
        // Only the length and the two computation fields differ from `quick`'s training.
        let mut t = long.train.clone();
        assert!(t.simd_math && t.direct_convs);
        t.preset = "quick".into();
        t.races = 60;
        t.checkpoint_every = 12;
        t.simd_math = false;
        t.direct_convs = false;
        assert_eq!(t, quick.train);
        // The same training seeds as `quick`'s replicates: seed k's first races differ only by
        // the kernels.
        assert_eq!(
            long.train_config(Method::Dlc, 2).seed,
            quick.train_config(Method::Dlc, 2).seed
        );
    }

    #[test]
    fn seeds_differ_per_replicate_and_method_configs_differ_only_in_method_and_seed() {
        let cfg = ReproduceConfig::preset("smoke", 7).unwrap();
        let a = cfg.train_config(Method::Dlc, 0);
        let b = cfg.train_config(Method::Dlc, 1);
        assert_ne!(a.seed, b.seed);
        let j = cfg.train_config(Method::Joint, 0);
        assert_eq!(
            DlcConfig {
                method: Method::Dlc,
                ..j.clone()
            },
            a
        );
    }

    #[test]
    fn a_directory_of_another_experiment_is_refused() {
        let dir = std::env::temp_dir().join(format!("mcr-reproduce-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        open(&dir, &ReproduceConfig::preset("smoke", 0).unwrap()).unwrap();
        open(&dir, &ReproduceConfig::preset("smoke", 0).unwrap()).unwrap();
        let e = open(&dir, &ReproduceConfig::preset("smoke", 1).unwrap()).unwrap_err();
        assert!(e.to_string().contains("different experiment"), "{e}");
        assert!(e.to_string().contains("differs in master_seed"), "{e}");
        assert!(!e.to_string().contains("resume as finished"), "{e}");
        // Only the evaluations differ: the message names the fields and how to keep the trainings.
        let mut evals = ReproduceConfig::preset("smoke", 0).unwrap();
        evals.max_steps += 1;
        evals.races_per_pairing += 2;
        let e = open(&dir, &evals).unwrap_err().to_string();
        let smoke = ReproduceConfig::preset("smoke", 0).unwrap();
        let want = format!(
            "differs in max_steps: {} → {}, races_per_pairing: {} → {})",
            smoke.max_steps, evals.max_steps, smoke.races_per_pairing, evals.races_per_pairing
        );
        assert!(e.contains(&want), "{e}");
        assert!(e.contains("resume as finished"), "{e}");
        // A training field is named with its prefix, and then the trainings are not offered.
        let mut train = ReproduceConfig::preset("smoke", 0).unwrap();
        train.train.races += 1;
        let e = open(&dir, &train).unwrap_err().to_string();
        assert!(e.contains("differs in train.races"), "{e}");
        assert!(!e.contains("resume as finished"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn units_that_never_ran_are_named_and_started_ones_are_not() {
        let dir =
            std::env::temp_dir().join(format!("mcr-reproduce-pending-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cfg = ReproduceConfig::preset("smoke", 0).unwrap();
        let all: Vec<String> = plan(&cfg)
            .iter()
            .filter(|u| **u != Unit::Report)
            .map(Unit::id)
            .collect();
        assert_eq!(not_started(&dir, &cfg), all);
        let started = [
            Unit::parse("train:dlc:s0").unwrap(),
            Unit::parse("tournament:s1:0").unwrap(),
        ];
        for u in &started {
            std::fs::create_dir_all(unit_dir(&dir, u).unwrap()).unwrap();
        }
        let pending = not_started(&dir, &cfg);
        assert_eq!(pending.len(), all.len() - 2);
        for u in &started {
            assert!(!pending.contains(&u.id()), "{} started", u.id());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
