//! The statistics the report uses, as docs/statistics.md defines them (rliable 1.2.0 conventions):
//! IQM / mean / median aggregates, stratified-bootstrap percentile CIs, probability of improvement,
//! performance profiles and batch Bradley–Terry ratings on the Elo scale.
//!
//! # Data model
//! A [`Scores`] value is one method's `runs × tasks` score matrix, stored task-major
//! (`tasks[t][r]`). Tasks may hold different numbers of runs (a ragged matrix): every statistic below
//! is defined per task first, so this generalises rliable without changing any rectangular result.
//!
//! # Determinism of the bootstrap
//! Replicates are generated in fixed-size chunks of [`CHUNK`] replicates. Chunk `c` draws from
//! `ChaCha8Rng::seed_from_u64(seed)` with its stream set to `c` (ChaCha's 64-bit stream id), so
//! every replicate's resample depends only on `(seed, replicate index)` — never on how rayon
//! schedules chunks or how many threads it has. Run indices are drawn with Lemire's unbiased
//! multiply-shift method on `next_u64`, which is documented and stable, unlike `rand`'s
//! distribution internals. numpy's `RandomState` stream is not reproduced, so bootstrap bounds
//! differ from rliable's golden values by Monte-Carlo error (≈ ±0.005 at 50,000 replicates); point
//! estimates and P(X > Y) are exact (docs/statistics.md#checks-against-rliable).

use anyhow::{Result, bail, ensure};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;

/// Default number of bootstrap replicates (docs/statistics.md#stratified-bootstrap-cis).
pub const DEFAULT_REPS: usize = 50_000;
/// Replicates per RNG stream; fixed so results do not depend on the thread count.
pub const CHUNK: usize = 512;
/// Two scores closer than this are tied (docs/protocol.md#outcome-of-a-race).
pub use arena::race::TIE_EPS;

/// A point estimate with its 95 % percentile bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub point: f64,
    pub ci: [f64; 2],
}

/// One method's score matrix, task-major: `tasks[t]` holds the runs (seeds) of task `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scores {
    pub tasks: Vec<Vec<f64>>,
}

impl Scores {
    /// Validates: at least one task, every task at least one run, every score finite.
    pub fn new(tasks: Vec<Vec<f64>>) -> Result<Self> {
        ensure!(!tasks.is_empty(), "a score matrix needs at least one task");
        for (t, runs) in tasks.iter().enumerate() {
            ensure!(
                !runs.is_empty(),
                "task {t} has no runs: every task needs at least one score"
            );
            if let Some(x) = runs.iter().find(|x| !x.is_finite()) {
                bail!("task {t} holds a non-finite score ({x}); scores must be finite numbers");
            }
        }
        Ok(Self { tasks })
    }

    /// One task, the given runs (the common case: 5 seeds × 1 task).
    pub fn single_task(runs: Vec<f64>) -> Result<Self> {
        Self::new(vec![runs])
    }

    /// All scores, task after task.
    pub fn flat(&self) -> Vec<f64> {
        self.tasks.iter().flatten().copied().collect()
    }
}

/// The aggregates of docs/statistics.md (#iqm, #mean-and-median).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Aggregate {
    Iqm,
    Mean,
    Median,
}

impl Aggregate {
    pub const ALL: [Aggregate; 3] = [Aggregate::Iqm, Aggregate::Mean, Aggregate::Median];

    pub fn name(self) -> &'static str {
        match self {
            Aggregate::Iqm => "iqm",
            Aggregate::Mean => "mean",
            Aggregate::Median => "median_of_means",
        }
    }

    /// The aggregate of a (possibly resampled) matrix. `scratch` is reused between calls.
    pub fn eval(self, tasks: &[Vec<f64>], scratch: &mut Vec<f64>) -> f64 {
        match self {
            Aggregate::Iqm => {
                scratch.clear();
                for t in tasks {
                    scratch.extend_from_slice(t);
                }
                iqm_in_place(scratch)
            }
            Aggregate::Mean => tasks.iter().map(|t| mean(t)).sum::<f64>() / tasks.len() as f64,
            Aggregate::Median => {
                scratch.clear();
                scratch.extend(tasks.iter().map(|t| mean(t)));
                median_in_place(scratch)
            }
        }
    }
}

/// Arithmetic mean (NaN for an empty slice; callers validate first).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// IQM of a flat sample: scipy's `trim_mean(x, 0.25)`, i.e. drop `floor(0.25 n)` values from each end
/// and average the rest (docs/statistics.md#iqm).
pub fn iqm(x: &[f64]) -> f64 {
    iqm_in_place(&mut x.to_vec())
}

/// [`iqm`] without sorting: two `select_nth_unstable` partitions isolate the middle block in O(n).
pub fn iqm_in_place(x: &mut [f64]) -> f64 {
    let n = x.len();
    let cut = n / 4; // floor(0.25 n)
    let (lo, hi) = (cut, n - cut);
    if cut > 0 {
        x.select_nth_unstable_by(lo, f64::total_cmp);
        let rest = &mut x[lo..];
        rest.select_nth_unstable_by(hi - lo - 1, f64::total_cmp);
    }
    // After the partitions x[lo..hi] holds exactly the middle order statistics (in some order);
    // sum them in sorted order so the result does not depend on the partition's permutation.
    let mid = &mut x[lo..hi];
    mid.sort_unstable_by(f64::total_cmp);
    mean(mid)
}

/// Median (numpy convention: mean of the two middle values for even n).
pub fn median(x: &[f64]) -> f64 {
    median_in_place(&mut x.to_vec())
}

fn median_in_place(x: &mut [f64]) -> f64 {
    let n = x.len();
    let (_, &mut hi, _) = x.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        hi
    } else {
        let lo = x[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo + hi) / 2.0
    }
}

/// numpy's default (linear) percentile of sorted data, `q` in [0, 100]; arch's percentile interval,
/// which rliable uses, is built on it.
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 1 {
        return sorted[0];
    }
    let pos = q / 100.0 * (n - 1) as f64;
    let i = pos.floor() as usize;
    if i + 1 >= n {
        return sorted[n - 1];
    }
    let frac = pos - i as f64;
    sorted[i] + (sorted[i + 1] - sorted[i]) * frac
}

/// 95 % percentile interval of bootstrap replicates.
pub fn percentile_ci(reps: &mut [f64]) -> [f64; 2] {
    reps.sort_unstable_by(f64::total_cmp);
    [percentile_sorted(reps, 2.5), percentile_sorted(reps, 97.5)]
}

/// An unbiased uniform index in `0..n` (Lemire 2019, multiply-shift with rejection).
#[inline]
pub fn bounded(rng: &mut impl RngCore, n: usize) -> usize {
    let n = n as u64;
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = (rng.next_u64() as u128) * (n as u128);
        if (m as u64) >= threshold {
            return (m >> 64) as usize;
        }
    }
}

/// The RNG of bootstrap chunk `chunk` under master `seed` (see the module docs).
pub fn chunk_rng(seed: u64, chunk: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(chunk);
    rng
}

/// Runs `reps` bootstrap replicates in parallel, deterministic in `seed` alone.
///
/// `replicate(rng, buffers)` draws one replicate from `rng` and returns the statistic; `buffers` is a
/// per-chunk scratch value made by `init`, so replicates allocate nothing. Replicate `i` always
/// comes from chunk `i / CHUNK`, whatever the thread count.
pub fn bootstrap_replicates<B, I, F>(reps: usize, seed: u64, init: I, replicate: F) -> Vec<f64>
where
    I: Fn() -> B + Sync,
    F: Fn(&mut ChaCha8Rng, &mut B) -> f64 + Sync,
{
    let mut out = vec![0.0; reps];
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, slot)| {
        let mut rng = chunk_rng(seed, c as u64);
        let mut buf = init();
        for s in slot.iter_mut() {
            *s = replicate(&mut rng, &mut buf);
        }
    });
    out
}

/// Overwrites `dst` (same shape as `src`) with a stratified resample of `src`: within each task,
/// runs drawn with replacement (docs/statistics.md#stratified-bootstrap-cis).
#[inline]
pub fn resample_into(rng: &mut impl RngCore, src: &[Vec<f64>], dst: &mut [Vec<f64>]) {
    for (s, d) in src.iter().zip(dst.iter_mut()) {
        let n = s.len();
        for x in d.iter_mut() {
            *x = s[bounded(rng, n)];
        }
    }
}

/// Stratified-bootstrap 95 % CIs of several statistics of several independent score matrices,
/// computed on the same replicates (as rliable's `StratifiedIndependentBootstrap`: each matrix is
/// resampled on its own, within each task).
///
/// `stats[k](resampled)` gets the resampled matrices in the order of `inputs`.
pub fn bootstrap_cis<F>(
    inputs: &[&Scores],
    stats: &[F],
    reps: usize,
    seed: u64,
) -> Result<Vec<[f64; 2]>>
where
    F: Fn(&[Vec<Vec<f64>>], &mut Vec<f64>) -> f64 + Sync,
{
    ensure!(
        reps > 0,
        "the bootstrap needs at least one replicate (--reps ≥ 1; default {DEFAULT_REPS})"
    );
    let k = stats.len();
    // One replicate stream; statistic j of replicate i lands at [i * k + j].
    let total = reps * k;
    let mut flat = vec![0.0; total];
    let per_chunk = CHUNK * k;
    flat.par_chunks_mut(per_chunk)
        .enumerate()
        .for_each(|(c, slot)| {
            let mut rng = chunk_rng(seed, c as u64);
            let mut bufs: Vec<Vec<Vec<f64>>> = inputs.iter().map(|s| s.tasks.clone()).collect();
            let mut scratch = Vec::new();
            for rep in slot.chunks_mut(k) {
                for (src, dst) in inputs.iter().zip(bufs.iter_mut()) {
                    resample_into(&mut rng, &src.tasks, dst);
                }
                for (j, f) in stats.iter().enumerate() {
                    rep[j] = f(&bufs, &mut scratch);
                }
            }
        });
    Ok((0..k)
        .map(|j| {
            let mut col: Vec<f64> = flat.iter().skip(j).step_by(k).copied().collect();
            percentile_ci(&mut col)
        })
        .collect())
}

/// IQM, mean and median of one method with stratified-bootstrap CIs (one shared replicate set).
pub fn aggregate_estimates(
    scores: &Scores,
    reps: usize,
    seed: u64,
) -> Result<Vec<(Aggregate, Estimate)>> {
    let mut scratch = Vec::new();
    let points: Vec<f64> = Aggregate::ALL
        .iter()
        .map(|a| a.eval(&scores.tasks, &mut scratch))
        .collect();
    let stats: Vec<_> = Aggregate::ALL
        .iter()
        .map(|&a| move |m: &[Vec<Vec<f64>>], s: &mut Vec<f64>| a.eval(&m[0], s))
        .collect();
    let cis = bootstrap_cis(&[scores], &stats, reps, seed)?;
    Ok(Aggregate::ALL
        .iter()
        .zip(points)
        .zip(cis)
        .map(|((&a, point), ci)| (a, Estimate { point, ci }))
        .collect())
}

/// Mann–Whitney U/(n·m) of one task: P(X > Y) with ties counted ½
/// (docs/statistics.md#probability-of-improvement). O((n+m) log) by sorting, so large run counts
/// stay cheap.
pub fn mann_whitney(x: &[f64], y: &[f64], scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend_from_slice(y);
    scratch.sort_unstable_by(f64::total_cmp);
    let mut u = 0.0;
    for &xi in x {
        let below = scratch.partition_point(|&v| v < xi);
        let not_above = scratch.partition_point(|&v| v <= xi);
        u += below as f64 + 0.5 * (not_above - below) as f64;
    }
    u / (x.len() as f64 * y.len() as f64)
}

/// P(X > Y) averaged over tasks; X and Y must have the same number of tasks (task t of X is
/// compared with task t of Y).
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>], scratch: &mut Vec<f64>) -> f64 {
    x.iter()
        .zip(y)
        .map(|(a, b)| mann_whitney(a, b, scratch))
        .sum::<f64>()
        / x.len() as f64
}

/// P(X > Y) with its stratified independent bootstrap CI (X and Y resampled independently).
pub fn probability_of_improvement_estimate(
    x: &Scores,
    y: &Scores,
    reps: usize,
    seed: u64,
) -> Result<Estimate> {
    ensure!(
        x.tasks.len() == y.tasks.len(),
        "probability of improvement compares task by task: X has {} tasks, Y has {}",
        x.tasks.len(),
        y.tasks.len()
    );
    let point = probability_of_improvement(&x.tasks, &y.tasks, &mut Vec::new());
    let stat = |m: &[Vec<Vec<f64>>], s: &mut Vec<f64>| probability_of_improvement(&m[0], &m[1], s);
    let ci = bootstrap_cis(&[x, y], &[stat], reps, seed)?[0];
    Ok(Estimate { point, ci })
}

/// Performance profile: for each τ, the fraction of all runs×tasks scores strictly above τ.
pub fn performance_profile(scores: &Scores, taus: &[f64]) -> Vec<f64> {
    let flat = scores.flat();
    let n = flat.len() as f64;
    taus.iter()
        .map(|&t| flat.iter().filter(|&&x| x > t).count() as f64 / n)
        .collect()
}

/// `n` evenly spaced values from `lo` to `hi` inclusive (numpy `linspace`).
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => vec![],
        1 => vec![lo],
        _ => (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

// ---------------------------------------------------------------------------------------------
// Bradley–Terry ratings
// ---------------------------------------------------------------------------------------------

/// The outcome of one two-player game, from `a`'s side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Game {
    pub a: usize,
    pub b: usize,
    /// 1 = a won, 0 = b won, 0.5 = draw (docs/statistics.md#bradley-terry-ratings).
    pub score_a: f64,
}

/// Options of the Bradley–Terry fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BtOptions {
    /// Virtual drawn games added between every pair of players **[choice]**. Without it a player who
    /// won (or lost) every game has no finite maximum-likelihood rating, and players in disconnected
    /// groups have no common scale. 1 virtual draw per pair moves a 100-game pairing's ratings only
    /// slightly; 0 gives the plain MLE (and an error where it does not exist).
    pub prior_draws: f64,
    pub max_iter: usize,
    /// Stop when no log-strength moves more than this in one sweep.
    pub tol: f64,
}

impl Default for BtOptions {
    fn default() -> Self {
        Self {
            prior_draws: 1.0,
            max_iter: 100_000,
            tol: 1e-10,
        }
    }
}

/// Aggregated results: `wins[i][j]` = games i scored against j (draws ½), `games[i][j]` = games
/// between i and j (symmetric).
#[derive(Debug, Clone, PartialEq)]
pub struct PairTable {
    pub wins: Vec<Vec<f64>>,
    pub games: Vec<Vec<f64>>,
}

impl PairTable {
    pub fn from_games(n: usize, games: &[Game]) -> Result<Self> {
        let mut t = PairTable {
            wins: vec![vec![0.0; n]; n],
            games: vec![vec![0.0; n]; n],
        };
        for g in games {
            ensure!(
                g.a < n && g.b < n,
                "game between players {} and {} but only {n} players",
                g.a,
                g.b
            );
            ensure!(
                g.a != g.b,
                "a game needs two different players (got {} vs itself)",
                g.a
            );
            ensure!(
                g.score_a == 0.0 || g.score_a == 0.5 || g.score_a == 1.0,
                "a game's score must be 1 (win), 0.5 (draw) or 0 (loss), got {}",
                g.score_a
            );
            t.add(g.a, g.b, g.score_a, 1.0);
        }
        Ok(t)
    }

    fn add(&mut self, a: usize, b: usize, score_a: f64, weight: f64) {
        self.wins[a][b] += weight * score_a;
        self.wins[b][a] += weight * (1.0 - score_a);
        self.games[a][b] += weight;
        self.games[b][a] += weight;
    }
}

/// Batch Bradley–Terry by Hunter's (2004) MM iteration, returned on the Elo scale: rating_i =
/// 400·log10(γ_i), shifted so the mean rating is 1000 (docs/statistics.md#bradley-terry-ratings).
pub fn bradley_terry(table: &PairTable, opts: &BtOptions) -> Result<Vec<f64>> {
    bradley_terry_from(table, opts, None)
}

fn bradley_terry_from(
    table: &PairTable,
    opts: &BtOptions,
    start: Option<&[f64]>,
) -> Result<Vec<f64>> {
    let n = table.wins.len();
    ensure!(n > 0, "ratings need at least one player");
    if n == 1 {
        return Ok(vec![1000.0]);
    }
    let mut t = table.clone();
    if opts.prior_draws > 0.0 {
        for i in 0..n {
            for j in i + 1..n {
                t.add(i, j, 0.5, opts.prior_draws);
            }
        }
    }
    let w: Vec<f64> = (0..n).map(|i| t.wins[i].iter().sum()).collect();
    for i in 0..n {
        let played: f64 = t.games[i].iter().sum();
        ensure!(
            played > 0.0,
            "player {i} played no games: it cannot be rated"
        );
        ensure!(
            w[i] > 0.0 && w[i] < played,
            "player {i} {} every game, so it has no finite Bradley–Terry rating; use a prior (prior_draws > 0)",
            if w[i] <= 0.0 { "lost" } else { "won" }
        );
    }
    // γ in log space for the stopping rule; the MM step itself is on γ.
    let mut g: Vec<f64> = match start {
        Some(r) => r
            .iter()
            .map(|&x| 10f64.powf((x - 1000.0) / 400.0))
            .collect(),
        None => vec![1.0; n],
    };
    let mut converged = false;
    for _ in 0..opts.max_iter {
        let mut delta: f64 = 0.0;
        // Hunter's cyclic variant: each update uses the latest γ of the others.
        for i in 0..n {
            let mut denom = 0.0;
            for j in 0..n {
                if j != i && t.games[i][j] > 0.0 {
                    denom += t.games[i][j] / (g[i] + g[j]);
                }
            }
            let new = w[i] / denom;
            delta = delta.max((new.ln() - g[i].ln()).abs());
            g[i] = new;
        }
        // Normalise (geometric mean 1) to keep γ in range; BT is scale-free.
        let lg = g.iter().map(|x| x.ln()).sum::<f64>() / n as f64;
        for x in g.iter_mut() {
            *x /= lg.exp();
        }
        if delta < opts.tol {
            converged = true;
            break;
        }
    }
    ensure!(
        converged,
        "Bradley–Terry did not converge in {} iterations (is the comparison graph connected?)",
        opts.max_iter
    );
    let r: Vec<f64> = g.iter().map(|x| 400.0 * x.log10()).collect();
    let m = mean(&r);
    Ok(r.iter().map(|x| x - m + 1000.0).collect())
}

/// Bradley–Terry ratings with 95 % bootstrap CIs over games, stratified by pairing: each unordered
/// pair's games are resampled with replacement among themselves, so every pairing keeps its size
/// (the tournament's design) and only the outcomes vary.
pub fn bradley_terry_estimates(
    n: usize,
    games: &[Game],
    opts: &BtOptions,
    reps: usize,
    seed: u64,
) -> Result<Vec<Estimate>> {
    ensure!(!games.is_empty(), "ratings need at least one game");
    let table = PairTable::from_games(n, games)?;
    let point = bradley_terry(&table, opts)?;
    // Per unordered pair (i < j): the outcomes as i's score.
    let mut pairs: std::collections::BTreeMap<(usize, usize), Vec<f64>> = Default::default();
    for g in games {
        let (i, j, s) = if g.a < g.b {
            (g.a, g.b, g.score_a)
        } else {
            (g.b, g.a, 1.0 - g.score_a)
        };
        pairs.entry((i, j)).or_default().push(s);
    }
    let pairs: Vec<((usize, usize), Vec<f64>)> = pairs.into_iter().collect();
    let k = n;
    let total = reps * k;
    let mut flat = vec![0.0; total];
    let failed = std::sync::atomic::AtomicBool::new(false);
    flat.par_chunks_mut(CHUNK * k)
        .enumerate()
        .for_each(|(c, slot)| {
            let mut rng = chunk_rng(seed, c as u64);
            for rep in slot.chunks_mut(k) {
                let mut t = PairTable {
                    wins: vec![vec![0.0; n]; n],
                    games: vec![vec![0.0; n]; n],
                };
                for ((i, j), outs) in &pairs {
                    let m = outs.len();
                    for _ in 0..m {
                        t.add(*i, *j, outs[bounded(&mut rng, m)], 1.0);
                    }
                }
                match bradley_terry_from(&t, opts, Some(&point)) {
                    Ok(r) => rep.copy_from_slice(&r),
                    Err(_) => {
                        failed.store(true, std::sync::atomic::Ordering::Relaxed);
                    }
                }
            }
        });
    ensure!(
        !failed.into_inner(),
        "a bootstrap resample had no finite Bradley–Terry rating (a player won or lost every resampled game); use prior_draws > 0"
    );
    Ok((0..k)
        .map(|j| {
            let mut col: Vec<f64> = flat.iter().skip(j).step_by(k).copied().collect();
            Estimate {
                point: point[j],
                ci: percentile_ci(&mut col),
            }
        })
        .collect())
}

/// Expected score of a player rated `ra` against one rated `rb` under the Elo-scale BT model.
pub fn elo_expected(ra: f64, rb: f64) -> f64 {
    1.0 / (1.0 + 10f64.powf((rb - ra) / 400.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dlc() -> Scores {
        Scores::single_task(vec![0.62, 0.55, 0.71, 0.58, 0.66]).unwrap()
    }
    fn dreamer() -> Scores {
        Scores::single_task(vec![0.41, 0.47, 0.39, 0.52, 0.44]).unwrap()
    }
    fn random() -> Scores {
        Scores::single_task(vec![0.05, 0.02, 0.08, 0.03, 0.04]).unwrap()
    }

    /// Bootstrap bounds: our stream is not numpy's, so the golden bounds are matched within 0.005
    /// (Monte-Carlo error at 50,000 replicates is ≈ 0.002–0.005, see
    /// docs/statistics.md#checks-against-rliable; with this seed the percentiles land on the same
    /// lattice values as numpy).
    const CI_TOL: f64 = 0.005;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn golden_point_estimates_are_exact() {
        let mut s = Vec::new();
        for (m, iqm_v, mean_v) in [
            (dlc(), 0.62, 0.624),
            (dreamer(), 0.44, 0.446),
            (random(), 0.04, 0.044),
        ] {
            assert!(close(Aggregate::Iqm.eval(&m.tasks, &mut s), iqm_v, 1e-12));
            assert!(close(Aggregate::Mean.eval(&m.tasks, &mut s), mean_v, 1e-12));
        }
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    #[test]
    fn golden_bootstrap_cis_within_monte_carlo_error() {
        let golden = [
            (dlc(), [0.56, 0.6933], [0.576, 0.674]),
            (dreamer(), [0.3967, 0.5033], [0.408, 0.488]),
            (random(), [0.0233, 0.07], [0.028, 0.064]),
        ];
        for (i, (m, iqm_ci, mean_ci)) in golden.iter().enumerate() {
            let est = aggregate_estimates(m, DEFAULT_REPS, i as u64).unwrap();
            let iqm_e = est[0].1;
            let mean_e = est[1].1;
            for k in 0..2 {
                assert!(
                    close(iqm_e.ci[k], iqm_ci[k], CI_TOL),
                    "iqm ci {:?} vs {:?}",
                    iqm_e.ci,
                    iqm_ci
                );
                assert!(
                    close(mean_e.ci[k], mean_ci[k], CI_TOL),
                    "mean ci {:?} vs {:?}",
                    mean_e.ci,
                    mean_ci
                );
            }
        }
    }

    #[test]
    fn golden_probability_of_improvement_and_profile() {
        let e = probability_of_improvement_estimate(&dlc(), &dreamer(), 2000, 0).unwrap();
        assert_eq!(e.point, 1.0);
        let taus = linspace(0.0, 1.0, 11);
        let p = performance_profile(&dlc(), &taus);
        assert_eq!(
            p,
            vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.6, 0.2, 0.0, 0.0, 0.0]
        );
        // Ties count one half: identical samples give exactly 0.5.
        let mut s = Vec::new();
        assert_eq!(mann_whitney(&[1.0, 2.0], &[1.0, 2.0], &mut s), 0.5);
        assert_eq!(mann_whitney(&[1.0], &[1.0, 0.0, 2.0], &mut s), 0.5);
        assert!(close(mann_whitney(&[3.0, 1.0], &[2.0], &mut s), 0.5, 0.0));
    }

    #[test]
    fn iqm_matches_trim_mean_definition() {
        // n = 8: drop 2 from each end. n = 7: drop 1.
        assert!(close(
            iqm(&[8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]),
            4.5,
            1e-12
        ));
        assert!(close(
            iqm(&[10.0, 0.0, 1.0, 2.0, 3.0, 4.0, 100.0]),
            4.0,
            1e-12
        ));
        assert_eq!(iqm(&[5.0]), 5.0);
        // Agrees with a sort-based reference on awkward data.
        let mut rng = chunk_rng(7, 0);
        for n in 1..40 {
            let x: Vec<f64> = (0..n).map(|_| (bounded(&mut rng, 5)) as f64).collect();
            let mut s = x.clone();
            s.sort_by(f64::total_cmp);
            let c = n / 4;
            let reference = mean(&s[c..n - c]);
            assert!(close(iqm(&x), reference, 1e-12), "n = {n}");
        }
    }

    #[test]
    fn bootstrap_is_identical_across_thread_counts() {
        // 40 distinct scores in 3 tasks so the percentiles are not pinned to a few lattice values.
        let m = Scores::new(
            (0..3)
                .map(|t| {
                    (0..13 + t)
                        .map(|r| ((r * 37 + t * 11) % 23) as f64 * 0.1)
                        .collect()
                })
                .collect(),
        )
        .unwrap();
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| aggregate_estimates(&m, 5_000, 42).unwrap())
        };
        assert_eq!(run(1), run(2));
        assert_ne!(run(1), aggregate_estimates(&m, 5_000, 43).unwrap());
    }

    #[test]
    fn percentile_is_numpy_linear() {
        let s = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile_sorted(&s, 50.0), 2.5);
        assert!(close(percentile_sorted(&s, 2.5), 1.075, 1e-12));
        assert_eq!(percentile_sorted(&s, 100.0), 4.0);
    }

    #[test]
    fn bounded_is_in_range_and_covers() {
        let mut rng = chunk_rng(1, 3);
        let mut seen = [0usize; 5];
        for _ in 0..5000 {
            seen[bounded(&mut rng, 5)] += 1;
        }
        assert!(seen.iter().all(|&c| c > 900 && c < 1100), "{seen:?}");
    }

    #[test]
    fn bradley_terry_mm_solves_the_likelihood_equations() {
        // A beats B 7–3, B beats C 6–4 (one draw counts half each), A beats C 8–2.
        let mut games = Vec::new();
        let mut push = |a, b, wins_a: usize, draws: usize, n: usize| {
            for k in 0..n {
                let s = if k < wins_a {
                    1.0
                } else if k < wins_a + draws {
                    0.5
                } else {
                    0.0
                };
                games.push(Game { a, b, score_a: s });
            }
        };
        push(0, 1, 7, 0, 10);
        push(1, 2, 5, 2, 10);
        push(0, 2, 8, 0, 10);
        let t = PairTable::from_games(3, &games).unwrap();
        let opts = BtOptions {
            prior_draws: 0.0,
            ..Default::default()
        };
        let r = bradley_terry(&t, &opts).unwrap();
        assert!(close(mean(&r), 1000.0, 1e-9));
        assert!(r[0] > r[1] && r[1] > r[2]);
        // Score equations of the MLE: each player's actual score = its expected score.
        for i in 0..3 {
            let actual: f64 = t.wins[i].iter().sum();
            let expected: f64 = (0..3)
                .filter(|&j| j != i)
                .map(|j| t.games[i][j] * elo_expected(r[i], r[j]))
                .sum();
            assert!(
                close(actual, expected, 1e-6),
                "player {i}: {actual} vs {expected}"
            );
        }
        // Two players: closed form γa/γb = wa/wb.
        let t2 = PairTable::from_games(2, &games[..10]).unwrap();
        let r2 = bradley_terry(&t2, &opts).unwrap();
        assert!(close(r2[0] - r2[1], 400.0 * (7.0f64 / 3.0).log10(), 1e-6));
    }

    /// The Elo ratings (the MM fit with the default virtual draw) equal a direct maximum of the
    /// Bradley–Terry likelihood found by Newton's method on log-strengths, on a fixed 4-agent
    /// matrix with a cycle (A > B > C > A) and a weak D.
    #[test]
    fn elo_equals_a_direct_maximum_likelihood_fit() {
        // wins[i][j]: races i won against j (no draws), 20 races per pair.
        let wins = [
            [0.0, 13.0, 8.0, 17.0],
            [7.0, 0.0, 12.0, 15.0],
            [12.0, 8.0, 0.0, 16.0],
            [3.0, 5.0, 4.0, 0.0],
        ];
        let mut games = Vec::new();
        for i in 0..4 {
            for j in i + 1..4 {
                for k in 0..20 {
                    let s = if (k as f64) < wins[i][j] { 1.0 } else { 0.0 };
                    games.push(Game {
                        a: i,
                        b: j,
                        score_a: s,
                    });
                }
            }
        }
        let elo = bradley_terry(
            &PairTable::from_games(4, &games).unwrap(),
            &BtOptions::default(),
        )
        .unwrap();
        // Newton's method on β (β_0 = 0) with the prior's ½ win each way per pair.
        let n = 4;
        let w = |i: usize, j: usize| wins[i][j] + 0.5;
        let games_ij = 20.0 + 1.0;
        let mut beta = [0.0f64; 4];
        for _ in 0..50 {
            let m = n - 1;
            let mut grad = vec![0.0; m];
            let mut hess = vec![vec![0.0; m]; m];
            for i in 0..n {
                for j in 0..n {
                    if i == j {
                        continue;
                    }
                    let p = 1.0 / (1.0 + (beta[j] - beta[i]).exp());
                    if i > 0 {
                        grad[i - 1] += w(i, j) - games_ij * p;
                        hess[i - 1][i - 1] -= games_ij * p * (1.0 - p);
                        if j > 0 {
                            hess[i - 1][j - 1] += games_ij * p * (1.0 - p);
                        }
                    }
                }
            }
            // Solve hess · step = −grad by Gaussian elimination (the Hessian is negative definite).
            let mut a: Vec<Vec<f64>> = hess
                .iter()
                .zip(&grad)
                .map(|(r, g)| r.iter().copied().chain([-g]).collect())
                .collect();
            for c in 0..m {
                for r in c + 1..m {
                    let f = a[r][c] / a[c][c];
                    for k in c..=m {
                        a[r][k] -= f * a[c][k];
                    }
                }
            }
            let mut step = vec![0.0; m];
            for r in (0..m).rev() {
                let rest: f64 = (r + 1..m).map(|k| a[r][k] * step[k]).sum();
                step[r] = (a[r][m] - rest) / a[r][r];
            }
            for i in 1..n {
                beta[i] += step[i - 1];
            }
        }
        let direct: Vec<f64> = beta.iter().map(|b| 400.0 * b / 10f64.ln()).collect();
        let shift = 1000.0 - mean(&direct);
        for i in 0..n {
            assert!(
                close(elo[i], direct[i] + shift, 1e-6),
                "agent {i}: MM {} vs Newton {}",
                elo[i],
                direct[i] + shift
            );
        }
        assert!(
            elo[0] > elo[2] && elo[2] > elo[1] && elo[1] > elo[3],
            "{elo:?}"
        );
    }

    #[test]
    fn bradley_terry_perfect_record_needs_prior() {
        let games: Vec<Game> = (0..10)
            .map(|_| Game {
                a: 0,
                b: 1,
                score_a: 1.0,
            })
            .collect();
        let t = PairTable::from_games(2, &games).unwrap();
        let err = bradley_terry(
            &t,
            &BtOptions {
                prior_draws: 0.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("won every game"), "{err}");
        let r = bradley_terry(&t, &BtOptions::default()).unwrap();
        // 10.5 vs 0.5 points with one virtual draw.
        assert!(close(r[0] - r[1], 400.0 * 21f64.log10(), 1e-6));
    }

    #[test]
    fn bradley_terry_bootstrap_brackets_point_and_is_deterministic() {
        let mut games = Vec::new();
        for k in 0..40 {
            games.push(Game {
                a: 0,
                b: 1,
                score_a: if k % 4 == 0 { 0.0 } else { 1.0 },
            });
            games.push(Game {
                a: 1,
                b: 2,
                score_a: if k % 2 == 0 { 0.5 } else { 1.0 },
            });
            games.push(Game {
                a: 2,
                b: 0,
                score_a: if k % 5 == 0 { 1.0 } else { 0.0 },
            });
        }
        let opts = BtOptions::default();
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| bradley_terry_estimates(3, &games, &opts, 1000, 9).unwrap())
        };
        let a = run(1);
        assert_eq!(a, run(2));
        for e in &a {
            assert!(e.ci[0] <= e.point && e.point <= e.ci[1], "{e:?}");
            assert!(e.ci[1] - e.ci[0] > 1.0);
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        assert!(Scores::new(vec![]).is_err());
        assert!(Scores::new(vec![vec![]]).is_err());
        assert!(Scores::single_task(vec![f64::NAN]).is_err());
        assert!(aggregate_estimates(&dlc(), 0, 0).is_err());
        let x = Scores::new(vec![vec![1.0], vec![2.0]]).unwrap();
        assert!(probability_of_improvement_estimate(&x, &dlc(), 10, 0).is_err());
    }
}
