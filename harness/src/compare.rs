//! `harness compare`: agents raced against the committed baselines (docs/protocol.md#harness-compare).
//!
//! For each baseline seed K, one round robin (the protocol's: paired tracks, both start orders,
//! 1000-step races) of the given agents, the three committed methods of seed K (`baseline:M:sK`,
//! labelled `dlc`, `individual`, `joint`) and the fixed references `racer` and `random`, with
//! tournament seed 1000 + K, in `DIR/sK/` (an ordinary tournament run: it resumes). The leaderboard
//! pools the seeds: win ratio and mean race score are means over seeds with 95 % stratified-bootstrap
//! CIs (as panel A), the Bradley–Terry rating is fitted to every race of every seed with a bootstrap
//! over races stratified by pairing (a pairing's races of all seeds form one stratum), and the wins
//! against each method are summed over seeds.

use crate::figures::{self, Figure, IntervalsFigure, WinMatrixFigure};
use crate::report::{self, TournamentSummary};
use crate::run_dir::RunConfig;
use crate::stats::{self, BtOptions, Estimate, Scores};
use crate::tournament;
use anyhow::{Result, bail, ensure};
use baselines::{AgentSpec, LabeledSpec, Registry};
use dlc::Method;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The fixed references raced in every comparison besides the trained baselines.
pub const REFERENCES: [&str; 2] = ["racer", "random"];
/// Where `harness compare` writes its arguments (the root's manifest).
pub const MANIFEST: &str = "compare.json";
pub const LEADERBOARD_CSV: &str = "leaderboard.csv";
/// Bootstrap replicates of the leaderboard's CIs.
const REPS: usize = 2000;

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
            None => format!("baseline:{m}:s{k}"),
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

/// One agent's line of the leaderboard.
#[derive(Debug, Clone, PartialEq)]
pub struct Standing {
    pub agent: String,
    pub seeds: usize,
    pub races: usize,
    pub win_ratio: Estimate,
    pub mean_score: Estimate,
    pub rating: Estimate,
    /// Per method (in `Method::ALL` order): wins (draws ½) and races against it, over all seeds.
    pub vs_methods: Vec<(f64, usize)>,
}

/// The pooled leaderboard, best win ratio first, and the pooled win matrix (over all seeds).
#[derive(Debug, Clone, PartialEq)]
pub struct Leaderboard {
    pub standings: Vec<Standing>,
    pub labels: Vec<String>,
    pub points: Vec<Vec<f64>>,
    pub games: Vec<Vec<usize>>,
}

/// Pools tournaments that share their agents' labels (one per baseline seed).
pub fn leaderboard(runs: &[TournamentSummary]) -> Result<Leaderboard> {
    ensure!(
        !runs.is_empty(),
        "a leaderboard needs at least one tournament"
    );
    let labels = runs[0].labels.clone();
    for r in runs {
        ensure!(
            r.labels == labels,
            "the seeds' tournaments race different agents ({} vs {})",
            r.labels.join(", "),
            labels.join(", ")
        );
    }
    let k = labels.len();
    let mut points = vec![vec![0.0; k]; k];
    let mut games = vec![vec![0usize; k]; k];
    let mut bt_games = Vec::new();
    for r in runs {
        for i in 0..k {
            for j in 0..k {
                points[i][j] += r.points[i][j];
                games[i][j] += r.games[i][j];
            }
        }
        bt_games.extend(r.race_games.iter().copied());
    }
    let seed = crate::race::mix(&[crate::race::TAG_STATS, 0xC0, runs[0].config.races as u64]);
    let ratings = stats::bradley_terry_estimates(k, &bt_games, &BtOptions::default(), REPS, seed)?;
    let method_idx: Vec<Option<usize>> = Method::ALL
        .iter()
        .map(|m| labels.iter().position(|l| *l == m.to_string()))
        .collect();
    let mut standings = Vec::with_capacity(k);
    for i in 0..k {
        let per_seed = |f: &dyn Fn(&report::AgentSummary) -> f64| -> Result<Scores> {
            Scores::single_task(runs.iter().map(|r| f(&r.agents[i])).collect())
        };
        let est = |s: Scores, tag: u64| -> Result<Estimate> {
            let e = stats::aggregate_estimates(&s, REPS, crate::race::mix(&[seed, i as u64, tag]))?;
            Ok(e.into_iter()
                .find(|(a, _)| *a == stats::Aggregate::Mean)
                .expect("the mean is an aggregate")
                .1)
        };
        standings.push(Standing {
            agent: labels[i].clone(),
            seeds: runs.len(),
            races: runs.iter().map(|r| r.agents[i].races).sum(),
            win_ratio: est(per_seed(&|a| a.win_ratio)?, 1)?,
            mean_score: est(per_seed(&|a| a.mean_score)?, 2)?,
            rating: ratings[i],
            vs_methods: method_idx
                .iter()
                .map(|m| m.map_or((0.0, 0), |j| (points[i][j], games[i][j])))
                .collect(),
        });
    }
    standings.sort_by(|a, b| {
        b.win_ratio
            .point
            .total_cmp(&a.win_ratio.point)
            .then(b.rating.point.total_cmp(&a.rating.point))
    });
    Ok(Leaderboard {
        standings,
        labels,
        points,
        games,
    })
}

impl Leaderboard {
    /// Whether row agent `i` beats column agent `j` in the pooled win matrix (more than half).
    fn beats(&self, i: usize, j: usize) -> bool {
        self.games[i][j] > 0 && self.points[i][j] > 0.5 * self.games[i][j] as f64
    }

    /// Every distinct cycle of [`Self::cycle_text`], one per agent in one, in text order.
    pub fn cycles(&self) -> std::collections::BTreeSet<String> {
        self.labels
            .iter()
            .map(|l| self.cycle_text(l))
            .filter(|c| !c.is_empty())
            .collect()
    }

    /// [`Self::cycle_through`] the agent labelled `agent`, as `A > B > C > A`; empty if none.
    pub fn cycle_text(&self, agent: &str) -> String {
        self.labels
            .iter()
            .position(|l| l == agent)
            .and_then(|i| self.cycle_through(i))
            .map(|c| format!("{} > {}", c.join(" > "), c[0]))
            .unwrap_or_default()
    }

    /// A shortest cycle of "beats" through agent `i` (A beats B beats C beats A, labels in order,
    /// starting at `i`), if there is one: where a single rating hides one
    /// (docs/statistics.md#cycles). Breadth-first, so the cycle is as short as any.
    pub fn cycle_through(&self, i: usize) -> Option<Vec<String>> {
        let k = self.labels.len();
        let mut prev: Vec<Option<usize>> = vec![None; k];
        let mut seen = vec![false; k];
        let mut queue = std::collections::VecDeque::from([i]);
        seen[i] = true;
        while let Some(a) = queue.pop_front() {
            for b in 0..k {
                if !self.beats(a, b) {
                    continue;
                }
                if b == i {
                    let mut path = vec![a];
                    while let Some(p) = prev[*path.last().expect("non-empty")] {
                        path.push(p);
                    }
                    path.reverse();
                    return Some(path.iter().map(|&x| self.labels[x].clone()).collect());
                }
                if !seen[b] {
                    seen[b] = true;
                    prev[b] = Some(a);
                    queue.push_back(b);
                }
            }
        }
        None
    }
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
        let valid = dlc::harness_api::checkpoint_agent::BASELINE_SEEDS;
        for &k in &cfg.seeds {
            ensure!(
                k < valid,
                "--seeds {k}: the {} baselines have seeds 0..{valid} (0,1,2)",
                cfg.baselines
            );
        }
        ensure!(
            dlc::harness_api::checkpoint_agent::BASELINE_SETS.contains(&cfg.baselines.as_str()),
            "--baselines {}: the committed sets are {}",
            cfg.baselines,
            dlc::harness_api::checkpoint_agent::BASELINE_SETS.join(", ")
        );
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
    dlc::files::ensure_ours(out, MANIFEST, "comparison", &[])?;
    let _lock = dlc::files::DirLock::acquire(out)?;
    // A compare killed mid-write left its temp files here.
    dlc::files::remove_temp_files(out)?;
    dlc::files::write_atomic(
        &out.join(MANIFEST),
        serde_json::to_string_pretty(cfg)?.as_bytes(),
    )?;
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
    let lb = leaderboard(&runs)?;
    write(out, &lb, cfg)?;
    page(out, &lb, cfg)?;
    Ok(lb)
}

/// `index.html`: the leaderboard with its CIs, the figure, the pooled win matrix, and every race of
/// every seed, the first of each pairing with its replay (docs/protocol.md#results-pages).
pub fn page(out: &Path, lb: &Leaderboard, cfg: &CompareConfig) -> Result<PathBuf> {
    use crate::page::{Page, figure, table, watch_button};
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
                ci(&s.rating, 0),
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
                "rating [95% CI]",
            ],
            &rows,
            &["agent"],
        ) + "<p class=\"note\">Win ratio: wins (draws ½) over races, pooled over the seeds; CIs by \
            bootstrap over seeds. Rating: Bradley–Terry on the Elo scale (400 per factor of 10 in \
            the odds, mean 1000), fitted to every race, bootstrap CI. The numbers of \
            leaderboard.csv, rounded.</p>"
            + &figure(out, "leaderboard.png", "win ratios and win matrix"),
    );
    let mut header = vec!["row beats column".to_string()];
    header.extend(lb.labels.iter().cloned());
    let matrix: Vec<Vec<String>> = (0..lb.labels.len())
        .map(|i| {
            std::iter::once(lb.labels[i].clone())
                .chain((0..lb.labels.len()).map(|j| match lb.games[i][j] {
                    0 => "–".into(),
                    n => format!("{:.2}", lb.points[i][j] / n as f64),
                }))
                .collect()
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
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
    p.section(
        "Win matrix",
        table("win-matrix", &h, &matrix, &["row beats column"]) + &transitivity,
    );
    let mut races = Vec::new();
    for &k in &cfg.seeds {
        for r in crate::replay::recorded_races(&seed_dir(out, k))? {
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
    p.player();
    p.section("Races", t);
    p.write(out)
}

/// `--run DIR --stage N`: the stage of a reproduce experiment, checked against its
/// `reproduce.json`.
pub fn run_stage(dir: &Path, stage: usize) -> Result<RunStage> {
    let manifest = dir.join("reproduce.json");
    let text = std::fs::read_to_string(&manifest).map_err(|e| {
        anyhow::anyhow!(
            "--run {}: no reproduce.json ({e}); --run names the --out of a `harness reproduce`",
            dir.display()
        )
    })?;
    let cfg: crate::reproduce::ReproduceConfig = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a reproduce manifest: {e}", manifest.display()))?;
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

/// `leaderboard.csv` and `leaderboard.png`/`.svg`.
pub fn write(out: &Path, lb: &Leaderboard, cfg: &CompareConfig) -> Result<Vec<PathBuf>> {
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
        "rating",
        "rating_lo",
        "rating_hi",
    ]
    .map(String::from)
    .to_vec();
    for m in Method::ALL {
        header.push(format!("wins_vs_{m}"));
        header.push(format!("races_vs_{m}"));
    }
    header.push("cycle".into());
    let rows: Vec<Vec<String>> = lb
        .standings
        .iter()
        .enumerate()
        .map(|(r, s)| {
            let mut row = vec![
                (r + 1).to_string(),
                s.agent.clone(),
                s.seeds.to_string(),
                s.races.to_string(),
                f(s.win_ratio.point),
                f(s.win_ratio.ci[0]),
                f(s.win_ratio.ci[1]),
                f(s.mean_score.point),
                f(s.mean_score.ci[0]),
                f(s.mean_score.ci[1]),
                f(s.rating.point),
                f(s.rating.ci[0]),
                f(s.rating.ci[1]),
            ];
            for &(w, n) in &s.vs_methods {
                row.push(format!("{w}"));
                row.push(n.to_string());
            }
            row.push(lb.cycle_text(&s.agent));
            row
        })
        .collect();
    let csv = out.join(LEADERBOARD_CSV);
    report::write_csv(&csv, &header, &rows)?;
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
    Ok(vec![csv, png, svg])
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
        let order: Vec<usize> = lb
            .standings
            .iter()
            .map(|s| {
                lb.labels
                    .iter()
                    .position(|l| *l == s.agent)
                    .expect("a standing is an agent")
            })
            .collect();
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
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<()> {
        let p = self.parts();
        let left_fig = self.intervals(&p.labels, &p.win_ratios);
        let (lw, lh) = left_fig.size();
        let (title, body) = area.split_vertically(40);
        title
            .titled(&self.title, (figures::FONT, 24).into_font())
            .map_err(|e| anyhow::anyhow!("plotting failed: {e}"))?;
        let (left, right) = body.split_horizontally(lw);
        let (left, _) = left.split_vertically(lh);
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
            x_desc: "win ratio (draws ½), mean over baseline seeds, 95% bootstrap CI".into(),
            reference: 0.5,
            min_margin: 0.05,
            decimals: 2,
            note: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board(labels: &[&str], wins: &[&[f64]]) -> Leaderboard {
        let k = labels.len();
        Leaderboard {
            standings: vec![],
            labels: labels.iter().map(|l| l.to_string()).collect(),
            points: wins.iter().map(|r| r.to_vec()).collect(),
            games: (0..k)
                .map(|i| (0..k).map(|j| if i == j { 0 } else { 10 }).collect())
                .collect(),
        }
    }

    /// A beats B beats C beats A is found from each of the three, shortest first; D, beaten by
    /// all, is in no cycle; a tie (5 of 10) beats no one.
    #[test]
    fn cycles_of_the_win_matrix_are_found() {
        let lb = board(
            &["A", "B", "C", "D"],
            &[
                &[0.0, 7.0, 4.0, 9.0],
                &[3.0, 0.0, 6.0, 8.0],
                &[6.0, 4.0, 0.0, 10.0],
                &[1.0, 2.0, 0.0, 0.0],
            ],
        );
        assert_eq!(lb.cycle_text("A"), "A > B > C > A");
        assert_eq!(lb.cycle_text("B"), "B > C > A > B");
        assert_eq!(lb.cycle_text("C"), "C > A > B > C");
        assert_eq!(lb.cycle_text("D"), "");
        let tie = board(&["A", "B"], &[&[0.0, 5.0], &[5.0, 0.0]]);
        assert_eq!(tie.cycle_text("A"), "");
        let order = board(
            &["A", "B", "C"],
            &[&[0.0, 6.0, 7.0], &[4.0, 0.0, 6.0], &[3.0, 4.0, 0.0]],
        );
        assert!(order.labels.iter().all(|l| order.cycle_text(l).is_empty()));
    }
}
