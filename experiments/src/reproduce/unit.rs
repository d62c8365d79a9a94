//! A reproduce experiment's units (`train:dlc:s0`, `tournament:s0:50`, …): their ids as `--unit`
//! takes them, and the plan, every unit in an order that respects dependencies.

use super::ReproduceConfig;
use anyhow::Result;
use dlc::config::Method;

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
