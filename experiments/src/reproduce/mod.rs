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

mod layout;
mod run;
mod schedule;
mod unit;

pub use crate::report::REFERENCES;
pub use layout::{not_started, open};
pub use run::run_unit;
pub use schedule::run_units;
pub use unit::{Unit, plan};

use anyhow::{Result, bail};
use dlc::config::{DlcConfig, Method};
use foundation::seeds;
use serde::{Deserialize, Serialize};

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

#[cfg(test)]
mod tests {
    use super::*;
    use layout::unit_dir;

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
