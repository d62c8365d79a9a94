//! The committed baseline sets (`docs/dlc.md#weights-files`): each reference run's final weights,
//! `results/reference/SET/agents/METHOD-sK.safetensors`, raced as `baseline:[SET:]METHOD[:sK]` and
//! by `harness compare --baselines SET`.

use crate::config::Method;
use std::path::{Path, PathBuf};

/// One committed set: the trained agents of a reference run after its last training race.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BaselineSet {
    /// The reference run's preset, which names its directory.
    pub name: &'static str,
    /// Seeds `0..seeds`, one training per method each.
    pub seeds: usize,
    /// Training races behind the weights.
    pub races: usize,
}

/// Every committed set.
pub const BASELINE_SETS: [BaselineSet; 2] = [
    BaselineSet {
        name: "quick",
        seeds: 3,
        races: 60,
    },
    BaselineSet {
        name: "long",
        seeds: 5,
        races: 500,
    },
];

/// The set `baseline:METHOD[:sK]` and `harness compare` race unless one is named.
pub const DEFAULT_BASELINES: &str = "quick";

impl BaselineSet {
    /// The set called `name`, or an error listing the committed ones.
    pub fn named(name: &str) -> anyhow::Result<&'static BaselineSet> {
        BASELINE_SETS
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "no baseline set {name:?}; the committed sets are {}",
                    Self::listing()
                )
            })
    }

    /// The default set ([`DEFAULT_BASELINES`]).
    pub fn default_set() -> &'static BaselineSet {
        Self::named(DEFAULT_BASELINES).expect("the default set is one of BASELINE_SETS")
    }

    /// `quick (race 60, seeds s0–s2), long (race 500, seeds s0–s4)`.
    pub fn listing() -> String {
        let sets: Vec<String> = BASELINE_SETS
            .iter()
            .map(|s| format!("{} (race {}, seeds s0–s{})", s.name, s.races, s.seeds - 1))
            .collect();
        sets.join(", ")
    }

    /// Where the set's weights live: `$MCR_BASELINES/SET/agents/` if that variable is set, else
    /// the repository's `results/reference/SET/agents/`.
    pub fn dir(&self) -> PathBuf {
        match std::env::var_os("MCR_BASELINES") {
            Some(root) => PathBuf::from(root).join(self.name).join("agents"),
            None => Path::new(env!("CARGO_MANIFEST_DIR"))
                .parent()
                .expect("the dlc crate sits in the repository root")
                .join("results/reference")
                .join(self.name)
                .join("agents"),
        }
    }

    /// The weights file of method `m`, seed `k`, as the set names it (whether or not it exists).
    pub fn file(&self, m: Method, k: usize) -> PathBuf {
        self.dir().join(format!("{m}-s{k}.safetensors"))
    }
}

/// `baseline:[SET:]METHOD[:sK]` (the text after `baseline:`) → the committed weights file of that
/// set (the default one if none is named), method and seed (seed 0 if none is named).
pub fn baseline_path(arg: &str) -> anyhow::Result<PathBuf> {
    let valid = || {
        let methods: Vec<String> = Method::ALL.iter().map(|m| m.to_string()).collect();
        format!(
            "valid: baseline:[SET:]METHOD[:sK] with SET one of {} (default {DEFAULT_BASELINES}) and METHOD one of {}, e.g. baseline:dlc, baseline:joint:s2, baseline:long:dlc:s4",
            BaselineSet::listing(),
            methods.join(", ")
        )
    };
    let mut parts: Vec<&str> = arg.split(':').collect();
    let set = match parts.first() {
        Some(&first) if parts.len() > 1 && Method::parse(first).is_err() => {
            parts.remove(0);
            BaselineSet::named(first).map_err(|_| {
                anyhow::anyhow!("baseline:{arg}: no baseline set {first:?}; {}", valid())
            })?
        }
        _ => BaselineSet::default_set(),
    };
    let (method, seed) = match parts[..] {
        [m] => (m, "s0"),
        [m, k] => (m, k),
        _ => anyhow::bail!("baseline:{arg}: too many parts; {}", valid()),
    };
    let m = Method::parse(method)
        .map_err(|_| anyhow::anyhow!("baseline:{arg}: unknown method {method:?}; {}", valid()))?;
    let k: usize = seed
        .strip_prefix('s')
        .and_then(|k| k.parse().ok())
        .filter(|&k| k < set.seeds)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "baseline:{arg}: the {} set has no seed {seed:?} (it has s0–s{}); {}",
                set.name,
                set.seeds - 1,
                valid()
            )
        })?;
    let f = set.file(m, k);
    if !f.is_file() {
        let present: Vec<String> = (0..set.seeds)
            .filter(|&j| set.file(m, j).is_file())
            .map(|j| format!("s{j}"))
            .collect();
        anyhow::bail!(
            "baseline:{arg}: {} not found; the {} set's {m} weights here are {} (the committed baselines live in results/reference/{}/agents/ of the repository; MCR_BASELINES points elsewhere)",
            f.display(),
            set.name,
            if present.is_empty() {
                "none".to_string()
            } else {
                present.join(", ")
            },
            set.name
        );
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_is_named_or_the_default() {
        let quick = BaselineSet::named("quick").unwrap();
        let path = |arg: &str| baseline_path(arg).map_err(|e| format!("{e:#}"));
        assert_eq!(
            path("dlc").unwrap(),
            BaselineSet::default_set().file(Method::Dlc, 0)
        );
        assert_eq!(
            path("quick:joint:s2").unwrap(),
            quick.file(Method::Joint, 2)
        );
        assert_eq!(
            path("quick:individual").unwrap(),
            quick.file(Method::Individual, 0)
        );
        let e = path("medium:dlc").unwrap_err();
        assert!(
            e.contains("no baseline set \"medium\"") && e.contains("quick (race 60, seeds s0–s2)"),
            "{e}"
        );
        let e = path("quick:dlc:s3").unwrap_err();
        assert!(e.contains("no seed \"s3\" (it has s0–s2)"), "{e}");
        let e = path("long:dlc:s5").unwrap_err();
        assert!(e.contains("no seed \"s5\" (it has s0–s4)"), "{e}");
        let e = path("quick:dlc:s1:x").unwrap_err();
        assert!(e.contains("too many parts"), "{e}");
        assert_eq!(
            BaselineSet::named("long")
                .unwrap()
                .file(Method::Dlc, 4)
                .file_name()
                .unwrap(),
            "dlc-s4.safetensors"
        );
    }
}
