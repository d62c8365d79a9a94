//! What a run directory holds: a tournament or an evaluation, its agents and its race settings,
//! and one race of it (`Job`) as the schedule lays it out.

use crate::race::{self, DirectionChoice, RaceSetup, StartChoice};
use anyhow::{Result, ensure};
use baselines::{LabeledSpec, Registry};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The most races one run directory holds (the paper's largest run has 300 per tournament).
pub const MAX_RACES: usize = 1_000_000;

/// What kind of unit a run directory holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunKind {
    Tournament,
    Eval,
}

/// Everything that determines a run's rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub kind: RunKind,
    pub agents: Vec<LabeledSpec>,
    /// Races per pairing (tournament) or races in total (eval).
    pub races: usize,
    pub seed: u64,
    pub direction: DirectionChoice,
    pub start_order: StartChoice,
    pub max_steps: u32,
    /// A tournament's field: `Some(n)` races each agent after the first n against each of those n
    /// and against no other (the references against a stage's methods); `None` is the round robin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<usize>,
    /// Free labels carried into reports, e.g. `preset`, `stage`, `replicate`, `baseline`.
    #[serde(default)]
    pub meta: BTreeMap<String, String>,
}

impl RunConfig {
    /// A tournament config with the protocol's defaults.
    pub fn tournament(agents: Vec<LabeledSpec>, races_per_pairing: usize, seed: u64) -> Self {
        Self {
            kind: RunKind::Tournament,
            agents,
            races: races_per_pairing,
            seed,
            direction: DirectionChoice::Random,
            start_order: StartChoice::Identity,
            max_steps: 1000,
            field: None,
            meta: BTreeMap::new(),
        }
    }

    /// A single-agent evaluation config (num_agents = 1).
    pub fn eval(agent: LabeledSpec, races: usize, seed: u64) -> Self {
        Self {
            kind: RunKind::Eval,
            agents: vec![agent],
            ..Self::tournament(vec![], races, seed)
        }
    }

    /// Checks the config and builds every agent once before anything runs.
    pub fn validate(&self, registry: &Registry) -> Result<()> {
        let what = match self.kind {
            RunKind::Tournament => "--races-per-pairing",
            RunKind::Eval => "--races",
        };
        ensure!(
            self.races <= MAX_RACES,
            "{what} must be at most {MAX_RACES}, got {}",
            self.races
        );
        let total = self.races * self.pairings().len().max(1);
        ensure!(
            total <= MAX_RACES,
            "a run holds at most {MAX_RACES} races; {} pairings × {} races is {total}",
            self.pairings().len(),
            self.races
        );
        ensure!(
            self.max_steps > 0,
            "max_steps must be at least 1 (the original's TimeLimit is 1000)"
        );
        let mut seen = BTreeSet::new();
        for a in &self.agents {
            ensure!(
                seen.insert(a.label.clone()),
                "agent `{}` appears twice; each agent must be distinct (e.g. random:seed=1,random:seed=2)",
                a.label
            );
            registry.check_spec(&a.spec)?;
        }
        match self.kind {
            RunKind::Tournament => {
                ensure!(
                    self.agents.len() >= 2,
                    "a tournament needs at least two agents (got {})",
                    self.agents.len()
                );
                if let Some(n) = self.field {
                    ensure!(
                        (1..self.agents.len()).contains(&n),
                        "a tournament's field must hold at least one agent and leave at least one to \
                         race it: {n} of {} agents",
                        self.agents.len()
                    );
                }
                ensure!(
                    self.races >= 2 && self.races.is_multiple_of(2),
                    "--races-per-pairing must be a positive even number (each track is raced twice with the start \
                     slots swapped), got {}",
                    self.races
                );
            }
            RunKind::Eval => {
                ensure!(self.field.is_none(), "an evaluation has no field");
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
        Ok(())
    }

    /// Race `r` of `pairing` on track `track` with `cars` cars: its seeds derive from the run's
    /// (docs/protocol.md#seeds).
    pub fn race_setup(&self, track: usize, pairing: usize, r: usize, cars: usize) -> RaceSetup {
        RaceSetup {
            track_seed: race::track_seed(self.seed, track as u64),
            direction: self.direction,
            start_order: self.start_order,
            agent_seeds: (0..cars)
                .map(|c| race::agent_seed(self.seed, pairing as u64, r as u64, c as u64))
                .collect(),
            max_steps: self.max_steps,
        }
    }

    /// The pairings (a, b) with a < b, in order: every pair, or with a field of n the pairs of a
    /// field agent (a < n) and another (b ≥ n).
    pub fn pairings(&self) -> Vec<(usize, usize)> {
        let k = self.agents.len();
        (0..k)
            .flat_map(|a| (a + 1..k).map(move |b| (a, b)))
            .filter(|&(a, b)| self.field.is_none_or(|n| a < n && b >= n))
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
