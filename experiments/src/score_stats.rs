//! rliable-style aggregates of any score table (docs/statistics.md): what `harness stats` prints.
//!
//! Rows are grouped by the `group` column (the method); within a group, by `task` (one task if
//! absent) and `run` (the seed). A run's score is the mean of its rows, so a CSV with several rows
//! per (group, task, run) — e.g. races of one seed — is reduced to one score per run first.
//! Output: `{"groups": {G: {"iqm": {"point", "ci"}, "mean": …, "median_of_means": …}},
//! "probability_of_improvement": {"A>B": {"point", "ci"}}}`, with groups and pairs in sorted order.

use crate::stats::{self, Estimate, Scores};
use crate::table::Table;
use anyhow::{Result, bail, ensure};
use foundation::seeds;
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

/// Which columns hold what, and the bootstrap's size and seed.
#[derive(Debug, Clone)]
pub struct Query {
    pub score: String,
    pub group: String,
    pub run: String,
    pub task: Option<String>,
    pub reps: usize,
    pub seed: u64,
}

/// group → task → run → scores.
type Grouped = BTreeMap<String, BTreeMap<String, BTreeMap<String, Vec<f64>>>>;

fn estimate_json(e: &Estimate) -> Value {
    json!({"point": e.point, "ci": [e.ci[0], e.ci[1]]})
}

/// The JSON document of `harness stats` for a table.
pub fn compute(t: &Table, a: &Query) -> Result<Value> {
    ensure!(
        a.reps > 0,
        "--reps must be at least 1 (default {})",
        stats::DEFAULT_REPS
    );
    let cs = t.col(&a.score)?;
    let cg = t.col(&a.group)?;
    let cr = t.col(&a.run)?;
    let ct = match &a.task {
        Some(c) => Some(t.col(c)?),
        None => None,
    };
    ensure!(
        !t.rows.is_empty(),
        "{} has a header but no rows",
        t.path.display()
    );
    let mut g: Grouped = BTreeMap::new();
    for r in 0..t.rows.len() {
        let row = &t.rows[r];
        ensure!(
            row.len() == t.header.len(),
            "{} row {} has {} fields, the header {}",
            t.path.display(),
            r + 2,
            row.len(),
            t.header.len()
        );
        let group = row[cg].trim();
        ensure!(
            !group.is_empty(),
            "{} row {}: empty `{}`",
            t.path.display(),
            r + 2,
            a.group
        );
        let task = ct.map(|c| row[c].trim().to_string()).unwrap_or_default();
        let x = t.num(r, cs)?;
        g.entry(group.into())
            .or_default()
            .entry(task)
            .or_default()
            .entry(row[cr].trim().into())
            .or_default()
            .push(x);
    }
    let matrices: BTreeMap<String, (Vec<String>, Scores)> = g
        .iter()
        .map(|(name, tasks)| {
            let names: Vec<String> = tasks.keys().cloned().collect();
            let m = Scores::new(
                tasks
                    .values()
                    .map(|runs| runs.values().map(|v| stats::mean(v)).collect())
                    .collect(),
            )?;
            Ok((name.clone(), (names, m)))
        })
        .collect::<Result<_>>()?;
    let mut groups = Map::new();
    for (gi, (name, (_, m))) in matrices.iter().enumerate() {
        let est = stats::aggregate_estimates(
            m,
            a.reps,
            seeds::stats_aggregates_bootstrap(a.seed, gi as u64),
        )?;
        let mut o = Map::new();
        for (agg, e) in est {
            o.insert(agg.name().into(), estimate_json(&e));
        }
        groups.insert(name.clone(), Value::Object(o));
    }
    let mut poi = Map::new();
    let names: Vec<&String> = matrices.keys().collect();
    for (xi, x) in names.iter().enumerate() {
        for (yi, y) in names.iter().enumerate() {
            if xi == yi {
                continue;
            }
            let (tx, mx) = &matrices[*x];
            let (ty, my) = &matrices[*y];
            if tx != ty {
                bail!(
                    "groups `{x}` and `{y}` have different tasks ({:?} vs {:?}); probability of improvement compares \
                     task by task, so every group needs the same tasks",
                    tx,
                    ty
                );
            }
            let e = stats::probability_of_improvement_estimate(
                mx,
                my,
                a.reps,
                seeds::stats_improvement_bootstrap(a.seed, xi as u64, yi as u64),
            )?;
            poi.insert(format!("{x}>{y}"), estimate_json(&e));
        }
    }
    Ok(json!({"groups": Value::Object(groups), "probability_of_improvement": Value::Object(poi)}))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(task: Option<&str>) -> Query {
        Query {
            score: "score".into(),
            group: "method".into(),
            run: "seed".into(),
            task: task.map(String::from),
            reps: 50_000,
            seed: 0,
        }
    }

    fn golden_table() -> Table {
        let data = [
            ("dlc", [0.62, 0.55, 0.71, 0.58, 0.66]),
            ("dreamer", [0.41, 0.47, 0.39, 0.52, 0.44]),
            ("random", [0.05, 0.02, 0.08, 0.03, 0.04]),
        ];
        let rows = data
            .iter()
            .flat_map(|(m, v)| {
                v.iter()
                    .enumerate()
                    .map(move |(s, x)| vec![m.to_string(), s.to_string(), x.to_string()])
            })
            .collect();
        Table {
            path: "golden.csv".into(),
            header: vec!["method".into(), "seed".into(), "score".into()],
            rows,
        }
    }

    #[test]
    fn golden_values_through_the_command() {
        let v = compute(&golden_table(), &args(None)).unwrap();
        let g = &v["groups"]["dlc"];
        assert!((g["iqm"]["point"].as_f64().unwrap() - 0.62).abs() < 1e-12);
        assert!((g["mean"]["point"].as_f64().unwrap() - 0.624).abs() < 1e-12);
        let lo = g["iqm"]["ci"][0].as_f64().unwrap();
        let hi = g["iqm"]["ci"][1].as_f64().unwrap();
        assert!(
            (lo - 0.56).abs() < 0.005 && (hi - 0.6933).abs() < 0.005,
            "{lo} {hi}"
        );
        assert_eq!(
            v["probability_of_improvement"]["dlc>dreamer"]["point"]
                .as_f64()
                .unwrap(),
            1.0
        );
        assert_eq!(
            v["probability_of_improvement"]["random>dlc"]["point"]
                .as_f64()
                .unwrap(),
            0.0
        );
        assert_eq!(
            v["probability_of_improvement"].as_object().unwrap().len(),
            6
        );
    }

    #[test]
    fn bad_columns_and_values_are_clear_errors() {
        let t = golden_table();
        let mut a = args(None);
        a.score = "points".into();
        let e = compute(&t, &a).unwrap_err().to_string();
        assert!(
            e.contains("no column `points`") && e.contains("method, seed, score"),
            "{e}"
        );
        let e = compute(&t, &args(Some("env"))).unwrap_err().to_string();
        assert!(e.contains("no column `env`"), "{e}");
        let mut t2 = t.clone();
        t2.rows[3][2] = "fast".into();
        assert!(
            compute(&t2, &args(None))
                .unwrap_err()
                .to_string()
                .contains("not a number")
        );
        let mut t3 = t.clone();
        t3.rows.clear();
        assert!(
            compute(&t3, &args(None))
                .unwrap_err()
                .to_string()
                .contains("no rows")
        );
        let mut a0 = args(None);
        a0.reps = 0;
        assert!(compute(&t, &a0).is_err());
    }
}
