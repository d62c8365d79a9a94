//! The results page `harness report` writes at the root of a directory of runs (a reproduce
//! experiment) or in a single tournament run (docs/protocol.md#results-pages): the figures, the
//! stage table, the reference levels, the win matrices, and the races of the round robins that
//! have replays, with the player.

use crate::page::{Page, esc, figure, table, watch_button};
use crate::table::Table;
use anyhow::Result;
use arena::run_dir::{self, RunKind};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A CSV beside the page as a table (its own header and cells), if it exists.
fn csv_section(p: &mut Page, dir: &Path, file: &str, heading: &str, note: &str) -> Result<()> {
    let path = dir.join(file);
    if !path.is_file() {
        return Ok(());
    }
    let t = Table::read(&path)?;
    let header: Vec<&str> = t.header.iter().map(String::as_str).collect();
    let left: Vec<&str> = header
        .iter()
        .copied()
        .filter(|h| matches!(*h, "panel" | "method" | "agent" | "reference"))
        .collect();
    let id = file.trim_end_matches(".csv").replace('_', "-");
    p.section(
        heading,
        format!(
            "<div class=\"scroll\">{}</div><p class=\"note\">{} <a href=\"{}\">{}</a></p>",
            table(&id, &header, &t.rows, &left),
            esc(note),
            esc(file),
            esc(file)
        ),
    );
    Ok(())
}

/// One win matrix: each cell the mean, over the round robins given (one per seed), of the row's
/// win ratio against the column (each run's `summary.csv`, columns `vs AGENT`).
fn pooled_win_matrix(id: &str, runs: &[&PathBuf]) -> Result<String> {
    let mut agents: Vec<String> = Vec::new();
    let mut sums: BTreeMap<(String, String), (f64, usize)> = BTreeMap::new();
    for run in runs {
        let t = Table::read(&run.join("summary.csv"))?;
        let agent = t.col("agent")?;
        for (r, row) in t.rows.iter().enumerate() {
            let a = &row[agent];
            if !agents.contains(a) {
                agents.push(a.clone());
            }
            for (c, h) in t.header.iter().enumerate() {
                let Some(b) = h.strip_prefix("vs ") else {
                    continue;
                };
                if row[c].is_empty() {
                    continue;
                }
                let e = sums.entry((a.clone(), b.to_string())).or_default();
                e.0 += t.num(r, c)?;
                e.1 += 1;
            }
        }
    }
    let labels: Vec<&str> = agents.iter().map(String::as_str).collect();
    Ok(crate::page::win_matrix(id, &labels, |i, j| {
        sums.get(&(agents[i].clone(), agents[j].clone()))
            .map(|(sum, n)| sum / *n as f64)
    }))
}

/// The methods' round robins' win matrices, one per stage over the seeds, the last stage first and
/// open; for a single tournament run, its own matrix. Empty if there is no round robin.
fn win_matrices(dir: &Path, runs: &[PathBuf]) -> Result<String> {
    let mut stages: BTreeMap<usize, Vec<&PathBuf>> = BTreeMap::new();
    for run in runs {
        let cfg = run_dir::read_config(run)?;
        if cfg.kind != RunKind::Tournament || !run.join("summary.csv").is_file() {
            continue;
        }
        if run == dir {
            return Ok(pooled_win_matrix("win-matrix", &[run])?
                + "<p class=\"note\">Each cell: the row's win ratio against the column (a draw counts \
                   half), from <a href=\"summary.csv\">summary.csv</a>.</p>");
        }
        let stage = cfg.meta.get("stage").and_then(|s| s.parse().ok());
        if let (Some(stage), false) = (stage, cfg.meta.contains_key("reference")) {
            stages.entry(stage).or_default().push(run);
        }
    }
    let mut body = String::new();
    for (i, (stage, rs)) in stages.iter().rev().enumerate() {
        body += &format!(
            "<details{}><summary>stage {stage} ({} seed{})</summary>{}</details>",
            if i == 0 { " open" } else { "" },
            rs.len(),
            if rs.len() == 1 { "" } else { "s" },
            pooled_win_matrix(&format!("win-matrix-{stage}"), rs)?
        );
    }
    if !body.is_empty() {
        body += "<p class=\"note\">Each cell: the row's win ratio against the column in the stage's \
                 round robins (a draw counts half), the mean over the seeds.</p>";
    }
    Ok(body)
}

/// Writes `dir/index.html` for the runs under `dir`, or for `dir` itself when `runs` is `[dir]`
/// (tournaments with replays get a race list).
pub fn write(dir: &Path, runs: &[PathBuf], preset: &str) -> Result<PathBuf> {
    // Nothing of the directory's own path goes in: a copy rebuilds the same page.
    let single = runs.len() == 1 && runs[0] == dir;
    let subtitle = if single {
        let cfg = run_dir::read_config(dir)?;
        format!(
            "one round robin of {} agents, {} races per pairing of {} steps",
            cfg.agents.len(),
            cfg.races,
            cfg.max_steps
        )
    } else {
        format!(
            "{} runs: round robins, single-agent runs and references",
            runs.len()
        )
    };
    let mut p = Page::new(format!("harness report: {preset}"), subtitle);
    let figs = figure(dir, "competition_combined.png", "panels A–D");
    if single {
        p.section(
            "Figures",
            figure(dir, "ratings.png", "ratings") + &figure(dir, "win_matrix.png", "win matrix"),
        );
        csv_section(
            &mut p,
            dir,
            "summary.csv",
            "Standings",
            "Per agent: races, wins, draws, losses, win ratio, mean score and tiles, and the rating with its 95 % CI.",
        )?;
    } else if !figs.is_empty() {
        p.section(
            "Figures",
            figs + "<p class=\"note\">A: round-robin win ratio per stage; B: the joint-model \
                    methods against individual; C: race scores in the round robins; D: scores \
                    alone on the track. Means over seeds with 95 % bootstrap CIs; dashed lines are \
                    the scripted references.</p>",
        );
    }
    csv_section(
        &mut p,
        dir,
        "stage_summary.csv",
        "Stages",
        "Per panel, method and stage: seeds, mean and IQM with 95 % CIs.",
    )?;
    csv_section(
        &mut p,
        dir,
        "reference_levels.csv",
        "Reference levels",
        "The scripted references' levels (the dashed lines).",
    )?;
    let matrices = win_matrices(dir, runs)?;
    if !matrices.is_empty() {
        p.section(if single { "Win matrix" } else { "Win matrices" }, matrices);
    }
    let mut rows = String::new();
    // The methods' round robins first, then the references'.
    let mut ordered: Vec<&PathBuf> = runs.iter().collect();
    ordered.sort_by_key(|r| {
        !r.strip_prefix(dir)
            .is_ok_and(|r| r.starts_with("tournament"))
    });
    for run in ordered {
        let cfg = run_dir::read_config(run)?;
        if cfg.kind != RunKind::Tournament || !run.join("replays").is_dir() {
            continue;
        }
        let rel = match run.strip_prefix(dir) {
            Ok(r) if r.as_os_str().is_empty() => ".".to_string(),
            Ok(r) => r.display().to_string(),
            Err(_) => run.display().to_string(),
        };
        for r in arena::replay::recorded_races(run)? {
            let Some(replay) = r.replay else {
                continue;
            };
            let vs = r.agents.join(" vs ");
            let name = if single {
                format!("race {}: {vs}", r.race)
            } else {
                format!("{rel} race {}: {vs}", r.race)
            };
            p.replay(name.clone(), replay);
            let scores: Vec<String> = r.scores.iter().map(|x| format!("{x:.1}")).collect();
            rows += &format!(
                "<tr><td class=\"agent\">{}</td><td>{}</td><td class=\"agent\">{}</td><td>{}</td><td class=\"agent\">{}</td><td>{}</td></tr>",
                esc(&rel),
                r.race,
                esc(&vs),
                esc(&scores.join(" / ")),
                esc(&r.winner),
                watch_button(&name)
            );
        }
    }
    if !rows.is_empty() {
        p.player();
        p.section(
            "Races with replays",
            format!(
                "<div class=\"scroll\"><table id=\"races\"><thead><tr><th class=\"agent\">run</th>\
                 <th>race</th><th class=\"agent\">cars</th><th>scores</th><th class=\"agent\">winner</th>\
                 <th></th></tr></thead><tbody>{rows}</tbody></table></div><p class=\"note\">The first \
                 race of every pairing; <code>harness replay --run DIR --race N</code> writes any other.</p>"
            ),
        );
    }
    p.write(dir)
}
