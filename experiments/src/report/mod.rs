//! Rebuilds every summary CSV and figure of a run directory from its raw CSVs (`harness report`),
//! so the numbers in a figure always come from the rows beside it.
//!
//! - A tournament directory (`run.json` kind `tournament`, `races.csv`) gets `summary.csv` (per
//!   agent: races, wins, draws, losses, win ratio with draws ½, mean score, …, its rating, and one
//!   `vs <agent>` win-ratio column per opponent: the pairwise win matrix), `win_matrix.csv` (long
//!   form), `ratings.csv` (Bradley–Terry, Elo scale, 95 % bootstrap CI over races), and the figures
//!   `win_matrix.{png,svg}` and `ratings.{png,svg}`.
//! - An eval directory (`scores.csv`) gets `eval_summary.csv`: mean, IQM and rliable's median of
//!   means (with one task, the mean) with 95 % bootstrap CIs over races, and the median race score.
//! - Any other directory is searched (recursively, in sorted order) for run directories; each is
//!   rebuilt, and runs whose `meta` carries `stage` and `replicate` (reproduce's tournaments and
//!   single-agent evals) are combined into panels A–D (docs/protocol.md#figures):
//!   `stage_summary.csv`, `panel_{A,B,C,D}.{png,svg}` and `competition_combined.{png,svg}`, plus
//!   `checkpoint_ratings.csv` (every checkpoint's Bradley–Terry rating within its tournament).
//!   Runs whose `meta` carries `reference` (reproduce's references units) give the panels' dashed
//!   levels instead, written to `reference_levels.csv`. Units that are missing or incomplete are
//!   listed in `missing.txt` and returned.
//!
//! Conventions of the stage panels: an agent's label is its method; B compares every method with
//! the run's `baseline` meta value (default `individual`, else the first agent).

mod eval;
mod stages;
mod tournament;

use eval::write_eval;
pub use eval::{EvalSummary, summarize_eval};
pub use stages::stage_panels;
use stages::{missing_units, stage_grid, write_panels};
pub use tournament::{
    AgentSummary, TournamentSummary, TrackRecord, summarize_tournament, write_tournament,
};

use crate::stats;

use anyhow::{Context, Result, ensure};
use arena::run_dir::{self, MANIFEST, RunKind};
use std::path::{Path, PathBuf};

/// The scripted references whose levels panels A–D draw (docs/protocol.md#figures).
pub const REFERENCES: [&str; 2] = ["racer", "random"];
/// Bootstrap replicates for ratings CIs (each replicate is one Bradley–Terry fit).
pub const RATING_REPS: usize = 10_000;
/// Bootstrap replicates for the CIs of eval summaries and panels.
pub const SUMMARY_REPS: usize = stats::DEFAULT_REPS;

pub(crate) fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?;
    foundation::files::write_atomic(path, &bytes)
}

/// Typed rows as a CSV (the header is the struct's field names); returns the path written.
pub(crate) fn write_rows<R: serde::Serialize>(path: &Path, rows: &[R]) -> Result<PathBuf> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?;
    foundation::files::write_atomic(path, &bytes)?;
    Ok(path.to_path_buf())
}

/// A summary number: six decimals.
fn f(x: f64) -> String {
    format!("{x:.6}")
}

/// [`f`]'s form for a typed row's field (`#[serde(serialize_with = "six")]`).
pub(crate) fn six<S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{x:.6}"))
}

/// Rebuilds one run directory's summaries and figures.
pub fn rebuild_run(dir: &Path) -> Result<Vec<PathBuf>> {
    let cfg = run_dir::read_config(dir)?;
    // What a report killed mid-write left here (a write of a live process is left alone).
    foundation::files::remove_dead_temp_files(dir)?;
    match cfg.kind {
        RunKind::Tournament => write_tournament(dir, &summarize_tournament(dir)?),
        RunKind::Eval => write_eval(dir, &summarize_eval(dir)?.1),
    }
}

/// What `report` did.
#[derive(Debug, Clone, Default)]
pub struct ReportOutcome {
    pub runs: Vec<PathBuf>,
    pub files: Vec<PathBuf>,
    /// Units named by the stage layout that are absent or incomplete.
    pub missing: Vec<String>,
}

fn find_runs(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    if dir.join(MANIFEST).is_file() {
        out.push(dir.to_path_buf());
        return Ok(());
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for s in subs {
        find_runs(&s, out)?;
    }
    Ok(())
}

/// `harness report --run DIR`.
pub fn rebuild(dir: &Path) -> Result<ReportOutcome> {
    ensure!(dir.is_dir(), "{} is not a directory", dir.display());
    if dir.join(MANIFEST).is_file() {
        // A single run: its errors are the command's errors. A round robin gets its own page.
        let mut files = rebuild_run(dir)?;
        if run_dir::read_config(dir)?.kind == RunKind::Tournament {
            let runs = [dir.to_path_buf()];
            files.push(crate::report_page::write(dir, &runs, "tournament")?);
        }
        return Ok(ReportOutcome {
            runs: vec![dir.to_path_buf()],
            files,
            missing: vec![],
        });
    }
    foundation::files::remove_dead_temp_files(dir)?;
    let mut runs = Vec::new();
    find_runs(dir, &mut runs)?;
    ensure!(
        !runs.is_empty(),
        "{} holds no run directories (no {MANIFEST} below it)",
        dir.display()
    );
    let mut out = ReportOutcome::default();
    let order = legend_order(&runs)?;
    let grid = stage_grid(dir, &runs, &mut out)?;
    out.missing.extend(missing_units(&grid.units));
    if !grid.checkpoint_ratings.is_empty() {
        out.files.push(write_rows(
            &dir.join("checkpoint_ratings.csv"),
            &grid.checkpoint_ratings,
        )?);
    }
    let grid_preset = grid.preset.clone();
    if !grid.cells.is_empty() {
        let preset = grid.preset.unwrap_or_else(|| "custom".into());
        out.files.extend(write_panels(
            dir,
            &grid.cells,
            &grid.levels,
            &order,
            &preset,
        )?);
    }
    let preset = grid_preset.unwrap_or_else(|| "runs".into());
    out.files
        .push(crate::report_page::write(dir, &runs, &preset)?);
    if out.missing.is_empty() {
        // A stale list from an earlier report would now be wrong.
        let _ = std::fs::remove_file(dir.join("missing.txt"));
    } else {
        let p = dir.join("missing.txt");
        foundation::files::write_atomic(&p, (out.missing.join("\n") + "\n").as_bytes())?;
        out.files.push(p);
    }
    Ok(out)
}

/// Legend and colour order: tournament agents in their given order, then any eval-only agents.
fn legend_order(runs: &[PathBuf]) -> Result<Vec<String>> {
    let mut order: Vec<String> = Vec::new();
    for want in [RunKind::Tournament, RunKind::Eval] {
        for run in runs {
            let cfg = run_dir::read_config(run)?;
            if cfg.kind == want && !cfg.meta.contains_key("reference") {
                for a in &cfg.agents {
                    if !order.contains(&a.label) {
                        order.push(a.label.clone());
                    }
                }
            }
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Table;
    use arena::run_dir::RunConfig;
    use arena::{eval, tournament};
    use baselines::{Registry, parse_labeled_list as entries_from_list};
    use std::collections::BTreeMap;

    /// A reproduce-shaped tree: 2 replicates × 2 stages of tournaments and evals, scripted agents
    /// standing in for the methods; one unit left out on purpose.
    #[test]
    fn stage_tree_gives_panels_and_names_missing_units() {
        let root = std::env::temp_dir().join(format!("mcr-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let reg = Registry::builtin();
        for rep in 0..2u64 {
            for stage in [0u64, 50] {
                let speed = 20 + stage / 2;
                let agents = entries_from_list(&format!(
                    "individual@pure-pursuit:speed={speed},joint@random:seed={rep},dlc@racer"
                ))
                .unwrap();
                let mut meta = BTreeMap::new();
                meta.insert("preset".to_string(), "test".to_string());
                meta.insert("stage".to_string(), stage.to_string());
                meta.insert("replicate".to_string(), rep.to_string());
                let mut t = RunConfig::tournament(agents.clone(), 2, rep);
                t.max_steps = 80;
                t.meta = meta.clone();
                tournament::run(
                    &t,
                    &root.join(format!("t/seed-{rep}/stage-{stage}")),
                    &reg,
                    false,
                )
                .unwrap();
                // The references against the stage's three "methods".
                let mut refs = t.clone();
                refs.field = Some(3);
                refs.agents
                    .extend(entries_from_list("racer,random").unwrap());
                refs.meta.insert("reference".into(), "against".into());
                tournament::run(
                    &refs,
                    &root.join(format!("r/seed-{rep}/stage-{stage}")),
                    &reg,
                    false,
                )
                .unwrap();
                for a in &agents {
                    if rep == 1 && stage == 50 && a.label == "joint" {
                        continue; // a missing single-agent unit
                    }
                    let mut e = RunConfig::eval(a.clone(), 2, rep);
                    e.max_steps = 80;
                    e.meta = meta.clone();
                    eval::run(
                        &e,
                        &root.join(format!("s/seed-{rep}/stage-{stage}/{}", a.label)),
                        &reg,
                        false,
                    )
                    .unwrap();
                }
            }
        }
        let out = rebuild(&root).unwrap();
        assert_eq!(out.runs.len(), 4 + 4 + 11);
        // The references runs give A and B a level per stage and no cell of their own.
        let levels = Table::read(&root.join("reference_levels.csv")).unwrap();
        let keys: Vec<String> = levels.rows.iter().map(|r| r[..4].join(" ")).collect();
        let want: Vec<String> = ["A", "B"]
            .iter()
            .flat_map(|p| {
                ["racer", "random"]
                    .iter()
                    .flat_map(move |a| ["0", "50"].map(|s| format!("{p} {a} {s} 2")))
            })
            .collect();
        assert_eq!(keys, want);
        let t = Table::read(&root.join("stage_summary.csv")).unwrap();
        let panels: std::collections::BTreeSet<&str> =
            t.rows.iter().map(|r| r[0].as_str()).collect();
        assert_eq!(panels.into_iter().collect::<Vec<_>>(), ["A", "B", "C", "D"]);
        // Panel A: 3 methods × 2 stages; B: joint and dlc only (vs individual).
        assert_eq!(t.rows.iter().filter(|r| r[0] == "A").count(), 6);
        assert!(
            t.rows
                .iter()
                .filter(|r| r[0] == "B")
                .all(|r| r[1] != "individual")
        );
        // Win ratios of a tournament's methods average to 1/2 (draws half).
        let a: Vec<f64> = t
            .rows
            .iter()
            .filter(|r| r[0] == "A" && r[2] == "0")
            .map(|r| r[4].parse().unwrap())
            .collect();
        assert!((a.iter().sum::<f64>() / 3.0 - 0.5).abs() < 1e-9);
        // D at stage 50 for joint has only one seed.
        let d: Vec<&Vec<String>> = t
            .rows
            .iter()
            .filter(|r| r[0] == "D" && r[1] == "joint" && r[2] == "50")
            .collect();
        assert_eq!(d[0][3], "1");
        for f in [
            "competition_combined.png",
            "competition_combined.svg",
            "panel_A.png",
            "panel_D.svg",
        ] {
            assert!(root.join(f).is_file(), "{f}");
        }
        let missing = std::fs::read_to_string(root.join("missing.txt")).unwrap();
        assert_eq!(
            out.missing,
            vec!["single replicate 1 stage 50 agent joint: no run directory".to_string()]
        );
        assert!(missing.contains("single replicate 1 stage 50 agent joint"));
        std::fs::remove_dir_all(&root).unwrap();
    }
}
