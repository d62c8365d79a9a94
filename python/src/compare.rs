//! `compare` for Python: `harness compare`'s tournaments and leaderboard, with spec strings and
//! Python callables as the agents, raced in-process (python/README.md).

use crate::agents::{registry, with_callables};
use crate::errors::{AgentSpecError, guard};
use baselines::{AgentSpec, LabeledSpec};
use experiments::compare::{self, CompareConfig};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::path::PathBuf;

/// Runs the comparison into `out` and returns its leaderboard as JSON `{"header": [...], "rows":
/// [[...], ...]}` (leaderboard.csv's columns, numbers in full). `entries` are `(label, spec)`
/// with `spec` a spec string or an adapter callable (raced as `python:LABEL`); `seeds` None races
/// every seed of the set.
#[pyfunction]
#[pyo3(signature = (entries, baselines, seeds, races_per_pairing, max_steps, out, references, progress))]
#[allow(clippy::too_many_arguments)]
pub fn compare_json(
    py: Python<'_>,
    entries: Vec<Bound<'_, PyTuple>>,
    baselines: String,
    seeds: Option<Vec<usize>>,
    races_per_pairing: usize,
    max_steps: u32,
    out: PathBuf,
    references: bool,
    progress: bool,
) -> PyResult<String> {
    guard(|| {
        let mut agents = Vec::new();
        let mut adapters = std::collections::BTreeMap::new();
        for e in &entries {
            let label: String = e.get_item(0)?.extract()?;
            let what = e.get_item(1)?;
            let spec = if let Ok(s) = what.extract::<String>() {
                let spec = AgentSpec::parse(&s).map_err(|e| AgentSpecError::new_err(e.0))?;
                registry()
                    .check_spec(&spec)
                    .map_err(|e| AgentSpecError::new_err(format!("agents[{label:?}]: {}", e.0)))?;
                spec
            } else {
                adapters.insert(label.clone(), what.unbind());
                AgentSpec {
                    name: "python".into(),
                    arg: Some(label.clone()),
                }
            };
            agents.push(LabeledSpec { label, spec });
        }
        // By default every seed of the set, as `harness compare`; an unknown set is a ValueError.
        let every = compare::default_seeds(&baselines).map_err(|e| {
            pyo3::exceptions::PyValueError::new_err(format!("baselines={baselines:?}: {e:#}"))
        })?;
        let seeds = seeds.unwrap_or(every);
        let cfg = CompareConfig {
            agents,
            baselines,
            seeds,
            races_per_pairing,
            max_steps,
            run: None,
            references,
        };
        let (registry, error) = with_callables(registry().clone(), adapters);
        // Ctrl-C ends the comparison before its next race; finished races stay in `out`.
        let (result, raised) =
            crate::signals::run(py, || compare::run(&cfg, &out, &registry, progress));
        if let Some(e) = raised {
            return Err(e);
        }
        if let Some(e) = error.lock().unwrap().take() {
            return Err(e);
        }
        let lb = result.map_err(crate::errors::race_err)?;
        let (header, rows) = compare::leaderboard_table(&lb);
        serde_json::to_string(&serde_json::json!({ "header": header, "rows": rows }))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    })
}
