//! The pooled leaderboard of `harness compare` (docs/statistics.md#the-leaderboard).
//!
//! Per agent: the win ratio and mean race score, means over the baseline seeds of each seed's
//! tracks, with 95 % CIs from a bootstrap of the tracks within each seed (so one seed's interval
//! shows its races' spread); the Elo rating (the Bradley–Terry fit to every race on Elo's scale)
//! with its bootstrap CI over races; the probability of improvement over every other agent
//! (rliable's, with seeds as its tasks and tracks as its runs); the wins against each method; and
//! a cycle of the pooled win matrix through the agent, where there is one.

use crate::report::{self, TournamentSummary};
use crate::stats::{self, BtOptions, Estimate, Scores};
use anyhow::{Result, ensure};
use dlc::Method;

/// Bootstrap replicates of the leaderboard's CIs.
pub const REPS: usize = 2000;

/// One agent's line of the leaderboard.
#[derive(Debug, Clone, PartialEq)]
pub struct Standing {
    pub agent: String,
    pub seeds: usize,
    pub races: usize,
    pub win_ratio: Estimate,
    pub mean_score: Estimate,
    /// The Bradley–Terry rating on Elo's scale (400 per factor of 10 in the odds, mean 1000).
    pub elo: Estimate,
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
    /// `improvement[i][j]`: the probability that agent i (in `labels` order) improves on agent j,
    /// with its CI; `None` on the diagonal.
    pub improvement: Vec<Vec<Option<Estimate>>>,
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
    let seed = foundation::seeds::leaderboard_bootstrap(runs[0].config.races as u64);
    let elo = stats::bradley_terry_estimates(k, &bt_games, &BtOptions::default(), REPS, seed)?;
    let method_idx: Vec<Option<usize>> = Method::ALL
        .iter()
        .map(|m| labels.iter().position(|l| *l == m.to_string()))
        .collect();
    let per_track = |i: usize, f: fn(&report::TrackRecord) -> f64| -> Result<Scores> {
        Scores::new(
            runs.iter()
                .map(|r| r.tracks[i].iter().filter(|t| t.races > 0).map(f).collect())
                .collect(),
        )
    };
    let scores: Vec<Scores> = (0..k)
        .map(|i| per_track(i, report::TrackRecord::mean_score))
        .collect::<Result<_>>()?;
    let mut standings = Vec::with_capacity(k);
    for i in 0..k {
        let mean = |s: &Scores, tag: u64| -> Result<Estimate> {
            mean_estimate(
                s,
                REPS,
                foundation::seeds::leaderboard_agent_bootstrap(seed, i as u64, tag),
            )
        };
        standings.push(Standing {
            agent: labels[i].clone(),
            seeds: runs.len(),
            races: runs.iter().map(|r| r.agents[i].races).sum(),
            win_ratio: mean(&per_track(i, report::TrackRecord::win_ratio)?, 1)?,
            mean_score: mean(&scores[i], 2)?,
            elo: elo[i],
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
            .then(b.elo.point.total_cmp(&a.elo.point))
    });
    Ok(Leaderboard {
        standings,
        labels,
        points,
        games,
        improvement: improvement(&scores, REPS, seed)?,
    })
}

/// The mean over tasks of each task's mean, with its stratified-bootstrap CI.
fn mean_estimate(s: &Scores, reps: usize, seed: u64) -> Result<Estimate> {
    let point = stats::Aggregate::Mean.eval(&s.tasks, &mut Vec::new());
    let stat = |m: &[Vec<Vec<f64>>], b: &mut Vec<f64>| stats::Aggregate::Mean.eval(&m[0], b);
    let ci = stats::bootstrap_cis(&[s], &[stat], reps, seed)?[0];
    Ok(Estimate { point, ci })
}

/// Every agent's probability of improvement over every other one, from their score matrices
/// (tasks = seeds, runs = tracks): rliable's P(X > Y) with its stratified independent bootstrap
/// CI. Each unordered pair is bootstrapped once; P(Y > X) = 1 − P(X > Y), replicate by replicate,
/// so its interval is the mirror image (docs/statistics.md#probability-of-improvement).
pub fn improvement(
    scores: &[Scores],
    reps: usize,
    seed: u64,
) -> Result<Vec<Vec<Option<Estimate>>>> {
    let k = scores.len();
    let mut out = vec![vec![None; k]; k];
    for i in 0..k {
        for j in i + 1..k {
            let e = stats::probability_of_improvement_estimate(
                &scores[i],
                &scores[j],
                reps,
                foundation::seeds::leaderboard_improvement_bootstrap(seed, i as u64, j as u64),
            )?;
            out[i][j] = Some(e);
            out[j][i] = Some(Estimate {
                point: 1.0 - e.point,
                ci: [1.0 - e.ci[1], 1.0 - e.ci[0]],
            });
        }
    }
    Ok(out)
}

impl Leaderboard {
    /// The agents' indices (into `labels`) in leaderboard order, best first.
    pub fn order(&self) -> Vec<usize> {
        self.standings
            .iter()
            .map(|s| {
                self.labels
                    .iter()
                    .position(|l| *l == s.agent)
                    .expect("a standing is an agent")
            })
            .collect()
    }

    /// The probability that agent `agent` improves on agent `over`, by label.
    pub fn improvement_of(&self, agent: &str, over: &str) -> Option<Estimate> {
        let i = self.labels.iter().position(|l| l == agent)?;
        let j = self.labels.iter().position(|l| l == over)?;
        self.improvement[i][j]
    }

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
            improvement: vec![vec![None; k]; k],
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

    /// The score matrices of `scripts/reference/rliable_improvement.py` (tasks = 2 seeds, runs = 6
    /// tracks).
    fn fixed_scores() -> Vec<Scores> {
        [
            [
                [812.0, 640.5, 701.2, 455.0, 690.0, 730.1],
                [520.3, 610.0, 598.8, 700.2, 640.0, 580.5],
            ],
            [
                [600.0, 640.5, 580.2, 710.9, 505.5, 650.0],
                [610.0, 415.2, 560.0, 590.1, 600.0, 633.3],
            ],
            [
                [580.0, 450.5, 660.2, 590.0, 545.5, 610.0],
                [630.0, 575.0, 540.0, 588.8, 620.0, 464.4],
            ],
        ]
        .iter()
        .map(|a| Scores::new(a.iter().map(|t| t.to_vec()).collect()).unwrap())
        .collect()
    }

    /// The probability of improvement equals rliable's (its `get_interval_estimates` with
    /// `probability_of_improvement`, 50,000 replicates, printed by the script): the points
    /// exactly, the CIs within Monte-Carlo error; the reverse direction is its mirror image.
    #[test]
    fn improvement_matches_rliable() {
        let imp = improvement(&fixed_scores(), 20_000, 7).unwrap();
        let rliable = [
            (0, 1, 0.6666666666666667, [0.4236, 0.875]),
            (0, 2, 0.75, [0.5278, 0.9306]),
            (1, 2, 0.6111111111111112, [0.375, 0.8333]),
        ];
        for (i, j, point, ci) in rliable {
            let e = imp[i][j].unwrap();
            assert!((e.point - point).abs() < 1e-12, "{i} over {j}: {e:?}");
            for k in 0..2 {
                assert!(
                    (e.ci[k] - ci[k]).abs() < 0.03,
                    "{i} over {j}: {e:?} vs {ci:?}"
                );
            }
            let r = imp[j][i].unwrap();
            assert!((r.point - (1.0 - e.point)).abs() < 1e-12);
            assert!((r.ci[0] - (1.0 - e.ci[1])).abs() < 1e-12);
            assert!((r.ci[1] - (1.0 - e.ci[0])).abs() < 1e-12);
        }
        assert!((0..3).all(|i| imp[i][i].is_none()));
    }

    /// With one seed the mean's interval comes from the tracks' spread: it has width, and holds
    /// the point; with every track equal it has none.
    #[test]
    fn one_seed_gets_an_interval_from_its_tracks() {
        let one = Scores::new(vec![vec![0.25, 0.5, 1.0, 0.75, 0.5, 0.0]]).unwrap();
        let e = mean_estimate(&one, 2000, 3).unwrap();
        assert!((e.point - 0.5).abs() < 1e-12);
        assert!(e.ci[0] < e.point && e.point < e.ci[1], "{e:?}");
        assert!(e.ci[1] - e.ci[0] > 0.2, "{e:?}");
        let flat = Scores::new(vec![vec![0.5; 6]]).unwrap();
        assert_eq!(mean_estimate(&flat, 2000, 3).unwrap().ci, [0.5, 0.5]);
    }
}
