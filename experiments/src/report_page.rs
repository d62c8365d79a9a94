//! The results page `harness report` writes at the root of a directory of runs (a reproduce
//! experiment; docs/protocol.md#results-pages): the figures, the stage table, the reference levels,
//! and the races of the round robins that have replays, with the player.

use crate::page::{Page, esc, figure, table, watch_button};
use crate::table::Table;
use anyhow::Result;
use arena::run_dir::{self, RunKind};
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

/// Writes `dir/index.html` for the runs under `dir` (tournaments with replays get a race list).
pub fn write(dir: &Path, runs: &[PathBuf], preset: &str) -> Result<PathBuf> {
    // Nothing of the directory's own path goes in: a copy rebuilds the same page.
    let mut p = Page::new(
        format!("harness report: {preset}"),
        format!(
            "{} runs: round robins, single-agent runs and references",
            runs.len()
        ),
    );
    let figs = figure(dir, "competition_combined.png", "panels A–D");
    if !figs.is_empty() {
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
        let rel = run.strip_prefix(dir).unwrap_or(run).display().to_string();
        for r in arena::replay::recorded_races(run)? {
            let Some(replay) = r.replay else {
                continue;
            };
            let vs = r.agents.join(" vs ");
            let name = format!("{rel} race {}: {vs}", r.race);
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
