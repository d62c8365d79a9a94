//! `harness compare`: agents raced against the committed baselines (docs/protocol.md#harness-compare).
//!
//! For each baseline seed K, one round robin (the protocol's: paired tracks, both start orders,
//! 1000-step races) of the given agents, the three committed methods of seed K (`baseline:SET:M:sK`,
//! labelled `dlc`, `individual`, `joint`) and the fixed references `racer` and `random`, with
//! tournament seed 1000 + K, in `DIR/sK/` (an ordinary tournament run: it resumes). The
//! [`leaderboard`] pools the seeds; `leaderboard.csv`, `improvement.csv`, the figure and
//! `index.html` show it.

use crate::figures::{self, Figure, IntervalsFigure, WinMatrixFigure};
use crate::leaderboard::{self, Leaderboard};
use crate::report;
use crate::stats::Estimate;
use anyhow::{Context, Result, bail, ensure};
use arena::run_dir::RunConfig;
use arena::tournament;
use baselines::{AgentSpec, LabeledSpec, Registry};
use dlc::Method;
use dlc::baseline_set::BaselineSet;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The fixed references raced in every comparison besides the trained baselines: the
/// experiment's own.
pub use crate::report::REFERENCES;
/// Where `harness compare` writes its arguments (the root's manifest).
pub const MANIFEST: &str = "compare.json";
pub const LEADERBOARD_CSV: &str = "leaderboard.csv";
pub const IMPROVEMENT_CSV: &str = "improvement.csv";

/// What a comparison races.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CompareConfig {
    pub agents: Vec<LabeledSpec>,
    /// The committed baseline set (`results/reference/SET/agents/`); unused with `run`.
    pub baselines: String,
    pub seeds: Vec<usize>,
    pub races_per_pairing: usize,
    pub max_steps: u32,
    /// The methods' checkpoints of one stage of a finished `harness reproduce` instead of the
    /// committed baselines (`harness compare --run DIR --stage N`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunStage>,
    /// Whether `racer` and `random` race as fixed references (`--no-references`: not).
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub references: bool,
}

/// One stage of a reproduce experiment: its directory as given, the stage and the run's preset.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunStage {
    pub dir: String,
    pub stage: usize,
    pub preset: String,
    /// The experiment's seed count (its `reproduce.json`).
    pub seeds: usize,
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

impl CompareConfig {
    /// The method spec of seed `k`: the committed baseline, or the run's checkpoint at the stage.
    fn method_spec(&self, m: Method, k: usize) -> String {
        match &self.run {
            None => format!("baseline:{}:{m}:s{k}", self.baselines),
            Some(r) => format!("checkpoint:{}/train/{m}-s{k}@{}", r.dir, r.stage),
        }
    }

    /// What the methods are, for titles and messages.
    pub fn source(&self) -> String {
        match &self.run {
            None => format!("{} baselines", self.baselines),
            Some(r) => format!("{} stage {}", r.dir, r.stage),
        }
    }
}

/// The round robin's agents for baseline seed `k`: the given agents, then the three methods, then
/// the references. A given agent with a reference's spec is that reference (raced once); a given
/// label that a baseline or reference already uses is an error.
pub fn roster(cfg: &CompareConfig, k: usize) -> Result<Vec<LabeledSpec>> {
    let mut out: Vec<LabeledSpec> = cfg.agents.clone();
    let references: &[&str] = if cfg.references { &REFERENCES } else { &[] };
    let fixed = Method::ALL
        .iter()
        .map(|m| (m.to_string(), cfg.method_spec(*m, k)))
        .chain(references.iter().map(|r| (r.to_string(), r.to_string())));
    for (label, spec) in fixed {
        let spec = AgentSpec::parse(&spec)?;
        if let Some(mine) = out.iter().find(|a| a.label == label) {
            if mine.spec == spec {
                continue;
            }
            bail!(
                "agent label {label:?} is taken by the comparison's own {label} ({spec}); give your agent another label: LABEL@{}",
                mine.spec
            );
        }
        out.push(LabeledSpec { label, spec });
    }
    Ok(out)
}

/// The tournament config of baseline seed `k`.
pub fn tournament_config(cfg: &CompareConfig, k: usize) -> Result<RunConfig> {
    let mut t = RunConfig::tournament(roster(cfg, k)?, cfg.races_per_pairing, 1000 + k as u64);
    t.max_steps = cfg.max_steps;
    let meta = match &cfg.run {
        None => vec![
            ("baselines", cfg.baselines.clone()),
            ("replicate", format!("s{k}")),
        ],
        // As `scripts/protocol_tournament.sh` has always labelled a stage's rerun.
        Some(r) => vec![
            ("preset", r.preset.clone()),
            ("replicate", k.to_string()),
            ("stage", r.stage.to_string()),
        ],
    };
    t.meta = meta.into_iter().map(|(a, b)| (a.to_string(), b)).collect();
    Ok(t)
}

/// The seeds a comparison of the committed baselines races when none are named: every seed of
/// the set.
pub fn default_seeds(baselines: &str) -> Result<Vec<usize>> {
    Ok((0..BaselineSet::named(baselines)?.seeds).collect())
}

/// Races (or resumes) the comparison into `out` and writes its leaderboard; returns it.
pub fn run(
    cfg: &CompareConfig,
    out: &Path,
    registry: &Registry,
    progress: bool,
) -> Result<Leaderboard> {
    ensure!(!cfg.seeds.is_empty(), "--seeds names no seed");
    if let Some(k) = (1..cfg.seeds.len()).find_map(|i| {
        cfg.seeds[..i]
            .contains(&cfg.seeds[i])
            .then_some(cfg.seeds[i])
    }) {
        bail!("--seeds: seed {k} is given twice (each seed is one round robin, counted once)");
    }
    ensure!(
        !out.exists() || out.is_dir(),
        "--out {}: is a file, not a directory (compare writes DIR/sK/ and DIR/leaderboard.csv)",
        out.display()
    );
    ensure!(
        !cfg.agents.is_empty() || cfg.run.is_some(),
        "name at least one agent to compare: --agent SPEC (e.g. --agent racer, --agent \"mine@external:python3 scripts/external_agent.py\")"
    );
    if let Some(r) = &cfg.run {
        for &k in &cfg.seeds {
            ensure!(
                k < r.seeds,
                "--seeds {k}: {} has seeds 0..{} (its reproduce.json)",
                r.dir,
                r.seeds
            );
        }
    } else {
        let set = BaselineSet::named(&cfg.baselines)
            .with_context(|| format!("--baselines {}", cfg.baselines))?;
        for &k in &cfg.seeds {
            ensure!(
                k < set.seeds,
                "--seeds {k}: the {} baselines have seeds 0..{} (0 to {})",
                set.name,
                set.seeds,
                set.seeds - 1
            );
        }
    }
    let configs: Vec<RunConfig> = cfg
        .seeds
        .iter()
        .map(|&k| tournament_config(cfg, k))
        .collect::<Result<_>>()?;
    // Every agent is built once before any race: a bad spec fails here, not after a seed's races.
    for c in &configs {
        c.validate(registry)?;
    }
    foundation::files::ensure_ours(out, MANIFEST, "comparison", &[])?;
    let _lock = foundation::files::DirLock::acquire(out)?;
    // A compare killed mid-write left its temp files here.
    foundation::files::remove_temp_files(out)?;
    foundation::files::write_manifest(&out.join(MANIFEST), cfg)?;
    let mut runs = Vec::new();
    for (&k, c) in cfg.seeds.iter().zip(&configs) {
        let dir = seed_dir(out, k);
        if progress {
            eprintln!(
                "compare: seed {k} ({} agents, {} races) in {}",
                c.agents.len(),
                c.races * c.pairings().len(),
                dir.display()
            );
        }
        tournament::run(c, &dir, registry, progress)?;
        report::rebuild_run(&dir)?;
        runs.push(report::summarize_tournament(&dir)?);
    }
    let lb = leaderboard::leaderboard(&runs)?;
    write(out, &lb, cfg)?;
    page(out, &lb, cfg)?;
    Ok(lb)
}

/// `index.html`: the leaderboard with its CIs, the figure, the pooled win matrix, and every race of
/// every seed, the first of each pairing with its replay (docs/protocol.md#results-pages).
pub fn page(out: &Path, lb: &Leaderboard, cfg: &CompareConfig) -> Result<PathBuf> {
    use crate::page::{Page, figure, table};
    let seeds: Vec<String> = cfg.seeds.iter().map(|k| format!("s{k}")).collect();
    let mut p = Page::new(
        "harness compare",
        format!(
            "{}; seeds {}; {} races per pairing of {} steps",
            cfg.source(),
            seeds.join(", "),
            cfg.races_per_pairing,
            cfg.max_steps
        ),
    );
    let ci = |e: &Estimate, d: usize| format!("{:.d$} [{:.d$}, {:.d$}]", e.point, e.ci[0], e.ci[1]);
    let rows: Vec<Vec<String>> = lb
        .standings
        .iter()
        .enumerate()
        .map(|(r, s)| {
            vec![
                (r + 1).to_string(),
                s.agent.clone(),
                s.seeds.to_string(),
                s.races.to_string(),
                ci(&s.win_ratio, 3),
                ci(&s.mean_score, 1),
                ci(&s.elo, 0),
            ]
        })
        .collect();
    p.section(
        "Leaderboard",
        table(
            "leaderboard",
            &[
                "rank",
                "agent",
                "seeds",
                "races",
                "win ratio [95% CI]",
                "mean score [95% CI]",
                "Elo [95% CI]",
            ],
            &rows,
            &["agent"],
        ) + "<p class=\"note\">Win ratio: wins (draws ½) over races; mean score: the env's \
            reward over a race. Both are means over the seeds, with 95 % CIs from a bootstrap of \
            the tracks within each seed. Elo: the Bradley–Terry fit to every race on Elo's scale \
            (400 per factor of 10 in the odds, mean 1000), with a bootstrap CI over races. The \
            numbers of leaderboard.csv, rounded.</p>"
            + &figure(out, "leaderboard.png", "win ratios and win matrix"),
    );
    // In leaderboard order, as the figure and the improvement matrix.
    let order = lb.order();
    let labels: Vec<&str> = order.iter().map(|&i| lb.labels[i].as_str()).collect();
    let matrix = crate::page::win_matrix("win-matrix", &labels, |a, b| {
        let (i, j) = (order[a], order[b]);
        (lb.games[i][j] > 0).then(|| lb.points[i][j] / lb.games[i][j] as f64)
    });
    let cycles = lb.cycles();
    let transitivity = if cycles.is_empty() {
        "<p class=\"note\">The win matrix is transitive: no agent beats one that beats one that beats it.</p>".to_string()
    } else {
        format!(
            "<p><b>Not transitive</b>, so a single rating hides a cycle: {}.</p>",
            cycles
                .iter()
                .map(|c| crate::page::esc(c))
                .collect::<Vec<_>>()
                .join("; ")
        )
    };
    p.section("Win matrix", matrix + &transitivity);
    p.section("Probability of improvement", improvement_table(lb));
    let races = races_section(&mut p, out, cfg)?;
    p.player();
    p.section("Races", races);
    p.write(out)
}

/// Every race of every seed, each with a button that plays its replay where it has one (the
/// replays go into `p`).
fn races_section(p: &mut crate::page::Page, out: &Path, cfg: &CompareConfig) -> Result<String> {
    use crate::page::watch_button;
    let mut races = Vec::new();
    for &k in &cfg.seeds {
        for r in arena::replay::recorded_races(&seed_dir(out, k))? {
            let name = format!("s{k} race {}: {}", r.race, r.agents.join(" vs "));
            let watch = match r.replay {
                Some(replay) => {
                    p.replay(name.clone(), replay);
                    watch_button(&name)
                }
                None => String::new(),
            };
            races.push((
                vec![
                    format!("s{k}"),
                    r.race.to_string(),
                    r.track_seed,
                    r.agents[0].clone(),
                    r.agents[1].clone(),
                    format!("{:.1}", r.scores[0]),
                    format!("{:.1}", r.scores[1]),
                    r.winner,
                ],
                watch,
            ));
        }
    }
    // The watch buttons are HTML, not text: the table is built here rather than by `table`.
    let mut t = String::from(
        "<div class=\"scroll\"><table id=\"races\"><thead><tr><th>seed</th><th>race</th><th>track seed</th>\
         <th class=\"agent\">car 0</th><th class=\"agent\">car 1</th><th>score 0</th><th>score 1</th>\
         <th class=\"agent\">winner</th><th></th></tr></thead><tbody>",
    );
    for (cells, watch) in &races {
        t += "<tr>";
        for (i, c) in cells.iter().enumerate() {
            let class = if matches!(i, 3 | 4 | 7) {
                " class=\"agent\""
            } else {
                ""
            };
            t += &format!("<td{class}>{}</td>", crate::page::esc(c));
        }
        t += &format!("<td>{watch}</td></tr>");
    }
    t += "</tbody></table></div><p class=\"note\">The first race of every pairing has a replay; \
          <code>harness replay --run DIR/sK --race N</code> writes any other.</p>";
    Ok(t)
}

/// The probability of improvement of each agent (row) over each other one (column), in
/// leaderboard order, with its CI.
fn improvement_table(lb: &Leaderboard) -> String {
    let order: Vec<&str> = lb.standings.iter().map(|s| s.agent.as_str()).collect();
    let mut header = vec!["P(row > column)"];
    header.extend(order.iter().copied());
    let rows: Vec<Vec<String>> = order
        .iter()
        .map(|a| {
            std::iter::once(a.to_string())
                .chain(order.iter().map(|b| match lb.improvement_of(a, b) {
                    Some(e) => format!("{:.2} [{:.2}, {:.2}]", e.point, e.ci[0], e.ci[1]),
                    None => "–".into(),
                }))
                .collect()
        })
        .collect();
    crate::page::table("improvement", &header, &rows, &["P(row > column)"])
        + "<p class=\"note\">The probability that the row agent's mean race score on a random \
           track of a seed beats the column agent's on a random track of the same seed (ties ½), \
           averaged over the seeds: rliable's probability of improvement with seeds as tasks and tracks as runs, \
           and its stratified bootstrap 95 % CI (improvement.csv). Above 0.5: the row agent \
           tends to score more.</p>"
}

/// `--run DIR --stage N`: the stage of a reproduce experiment, checked against its
/// `reproduce.json`.
pub fn run_stage(dir: &Path, stage: usize) -> Result<RunStage> {
    let manifest = dir.join("reproduce.json");
    let cfg: crate::reproduce::ReproduceConfig =
        foundation::files::read_manifest(&manifest, "reproduce manifest")?.ok_or_else(|| {
            anyhow::anyhow!(
                "--run {}: no reproduce.json; --run names the --out of a `harness reproduce`",
                dir.display()
            )
        })?;
    let every = cfg.train.checkpoint_every;
    ensure!(
        stage <= cfg.train.races && every > 0 && stage.is_multiple_of(every),
        "--stage {stage}: the stages of {} are 0, {every}, … {} (every {every} races)",
        dir.display(),
        cfg.train.races
    );
    Ok(RunStage {
        dir: dir.display().to_string(),
        stage,
        preset: cfg.preset.clone(),
        seeds: cfg.seeds as usize,
    })
}

/// `DIR/sK`: the round robin of seed K.
pub fn seed_dir(out: &Path, k: usize) -> PathBuf {
    out.join(format!("s{k}"))
}

fn f(x: f64) -> String {
    format!("{x:.6}")
}

/// One value of a leaderboard row: what `leaderboard.csv` writes (numbers to 6 decimals) and
/// `mcr_bench.compare` returns (numbers in full; a missing value is `None`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Cell {
    Count(usize),
    /// Wins with draws ½, written as counted (`3`, `3.5`).
    Points(f64),
    Number(f64),
    Text(String),
    Missing,
}

impl Cell {
    fn csv(&self) -> String {
        match self {
            Cell::Count(n) => n.to_string(),
            Cell::Points(w) => format!("{w}"),
            Cell::Number(x) => f(*x),
            Cell::Text(t) => t.clone(),
            Cell::Missing => String::new(),
        }
    }
}

/// `leaderboard.csv`'s header and rows, best first (docs/protocol.md#harness-compare).
pub fn leaderboard_table(lb: &Leaderboard) -> (Vec<String>, Vec<Vec<Cell>>) {
    let mut header: Vec<String> = [
        "rank",
        "agent",
        "seeds",
        "races",
        "win_ratio",
        "win_ratio_lo",
        "win_ratio_hi",
        "mean_score",
        "mean_score_lo",
        "mean_score_hi",
        "elo",
        "elo_lo",
        "elo_hi",
    ]
    .map(String::from)
    .to_vec();
    for m in Method::ALL {
        header.push(format!("wins_vs_{m}"));
        header.push(format!("races_vs_{m}"));
    }
    for m in Method::ALL {
        for c in ["", "_lo", "_hi"] {
            header.push(format!("p_improve_vs_{m}{c}"));
        }
    }
    header.push("cycle".into());
    let est = |e: &Estimate| [e.point, e.ci[0], e.ci[1]].map(Cell::Number);
    let rows = lb
        .standings
        .iter()
        .enumerate()
        .map(|(r, s)| {
            let mut row = vec![
                Cell::Count(r + 1),
                Cell::Text(s.agent.clone()),
                Cell::Count(s.seeds),
                Cell::Count(s.races),
            ];
            row.extend(est(&s.win_ratio));
            row.extend(est(&s.mean_score));
            row.extend(est(&s.elo));
            for &(w, n) in &s.vs_methods {
                row.extend([Cell::Points(w), Cell::Count(n)]);
            }
            for m in Method::ALL {
                match lb.improvement_of(&s.agent, &m.to_string()) {
                    Some(e) => row.extend(est(&e)),
                    None => row.extend([Cell::Missing, Cell::Missing, Cell::Missing]),
                }
            }
            row.push(Cell::Text(lb.cycle_text(&s.agent)));
            row
        })
        .collect();
    (header, rows)
}

/// A line of `improvement.csv`: P(agent > over) with its 95 % CI.
#[derive(serde::Serialize)]
struct ImprovementRow<'a> {
    agent: &'a str,
    over: &'a str,
    #[serde(serialize_with = "report::six")]
    probability: f64,
    #[serde(serialize_with = "report::six")]
    lo: f64,
    #[serde(serialize_with = "report::six")]
    hi: f64,
}

/// `leaderboard.csv`, `improvement.csv` and `leaderboard.png`/`.svg`.
pub fn write(out: &Path, lb: &Leaderboard, cfg: &CompareConfig) -> Result<Vec<PathBuf>> {
    let (header, cells) = leaderboard_table(lb);
    let rows: Vec<Vec<String>> = cells
        .iter()
        .map(|r| r.iter().map(Cell::csv).collect())
        .collect();
    let csv = out.join(LEADERBOARD_CSV);
    report::write_csv(&csv, &header, &rows)?;
    let mut pairs = Vec::new();
    for a in &lb.standings {
        for b in &lb.standings {
            if let Some(e) = lb.improvement_of(&a.agent, &b.agent) {
                pairs.push(ImprovementRow {
                    agent: &a.agent,
                    over: &b.agent,
                    probability: e.point,
                    lo: e.ci[0],
                    hi: e.ci[1],
                });
            }
        }
    }
    let improvement = report::write_rows(&out.join(IMPROVEMENT_CSV), &pairs)?;
    let fig = LeaderboardFigure {
        lb,
        title: format!(
            "harness compare: {}, seeds {}, {} races per pairing",
            cfg.source(),
            cfg.seeds
                .iter()
                .map(|k| format!("s{k}"))
                .collect::<Vec<_>>()
                .join(","),
            cfg.races_per_pairing
        ),
    };
    let [png, svg] = figures::save(&fig, &out.join("leaderboard"))?;
    Ok(vec![csv, improvement, png, svg])
}

/// Win ratio per agent with its CI (left) beside the pooled pairwise win matrix (right).
pub struct LeaderboardFigure<'a> {
    pub lb: &'a Leaderboard,
    pub title: String,
}

impl LeaderboardFigure<'_> {
    /// Labels, win ratios and the win matrix with its race counts, all in leaderboard order.
    fn parts(&self) -> Parts {
        let lb = self.lb;
        let order = lb.order();
        let ratio = order
            .iter()
            .map(|&i| {
                order
                    .iter()
                    .map(|&j| (lb.games[i][j] > 0).then(|| lb.points[i][j] / lb.games[i][j] as f64))
                    .collect()
            })
            .collect();
        let races = order
            .iter()
            .map(|&i| order.iter().map(|&j| lb.games[i][j]).collect())
            .collect();
        Parts {
            labels: lb.standings.iter().map(|s| s.agent.clone()).collect(),
            win_ratios: lb.standings.iter().map(|s| s.win_ratio).collect(),
            ratio,
            races,
        }
    }
}

struct Parts {
    labels: Vec<String>,
    win_ratios: Vec<Estimate>,
    ratio: Vec<Vec<Option<f64>>>,
    races: Vec<Vec<usize>>,
}

impl Parts {
    fn matrix(&self, title: String) -> WinMatrixFigure<'_> {
        WinMatrixFigure {
            labels: &self.labels,
            ratio: &self.ratio,
            races: &self.races,
            title,
        }
    }
}

impl Figure for LeaderboardFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let p = self.parts();
        let left = self.intervals(&p.labels, &p.win_ratios).size();
        let right = p.matrix(String::new()).size();
        (left.0 + right.0, left.1.max(right.1) + 40)
    }
    /// The two panels share their rows: the win ratios are drawn as tall as the matrix, with the
    /// same caption and axis space, so each agent's interval is level with its matrix row.
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<()> {
        let p = self.parts();
        let left_fig = self.intervals(&p.labels, &p.win_ratios);
        let (lw, _) = left_fig.size();
        let (title, body) = area.split_vertically(40);
        title
            .titled(&self.title, (figures::FONT, 24).into_font())
            .map_err(|e| anyhow::anyhow!("plotting failed: {e}"))?;
        let (left, right) = body.split_horizontally(lw);
        left_fig.draw(&left)?;
        p.matrix("pairwise win ratio, all seeds (row agent vs column agent)".into())
            .draw(&right)
    }
}

impl LeaderboardFigure<'_> {
    fn intervals<'b>(&self, labels: &'b [String], est: &'b [Estimate]) -> IntervalsFigure<'b> {
        IntervalsFigure {
            labels,
            estimates: est,
            title: "win ratio per agent".into(),
            x_desc: "win ratio (draws ½), mean over seeds; 95% CI: bootstrap over tracks within each seed".into(),
            reference: 0.5,
            min_margin: 0.05,
            decimals: 2,
            note: None,
        }
    }
}
