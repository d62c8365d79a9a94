//! The seed plan: every seed an experiment, a race or a bootstrap draws is one of these named
//! streams, each a fixed [`mix`] of a domain tag and its indices (the table of
//! docs/protocol.md#seeds and docs/statistics.md#determinism-of-the-bootstrap). The functions name
//! the derivations the code has always used: no value changes.

pub use baselines::seed::mix;

/// Domain tags of [`mix`], so no two streams coincide.
pub const TAG_TRACK: u64 = 0x7472_6163_6b00_0001; // "track"
pub const TAG_AGENT: u64 = 0x6167_656e_7400_0002; // "agent"
pub const TAG_STATS: u64 = 0x7374_6174_7300_0003; // "stats"
const TAG_TRAIN: u64 = 0x7472_6169_6e00_0001; // "train"
const TAG_TOURNAMENT: u64 = 0x746f_7572_6e00_0002; // "tourn"
const TAG_SINGLE: u64 = 0x7369_6e67_6c00_0003; // "singl"

/// The bootstrap streams under [`TAG_STATS`], one word each.
mod stats {
    pub const RATINGS: u64 = 1;
    pub const EVAL_SUMMARY: u64 = 2;
    pub const STAGE_PANELS: u64 = 3;
    pub const STATS_AGGREGATES: u64 = 10;
    pub const STATS_IMPROVEMENT: u64 = 11;
    pub const LEADERBOARD: u64 = 0xC0;
    pub const LEADERBOARD_IMPROVEMENT: u64 = 0x1A;
}

/// Track seed of track `t` under master seed `master`, below 2³¹ so the original Python env takes
/// it too. It depends on neither the pairing nor the stage: the paired design.
pub fn track(master: u64, t: u64) -> u64 {
    mix(&[TAG_TRACK, master, t]) >> 33
}

/// Reset seed of the agent in car `car` of race `race` of pairing `pairing`.
pub fn agent(master: u64, pairing: u64, race: u64, car: u64) -> u64 {
    mix(&[TAG_AGENT, master, pairing, race, car])
}

/// Training seed of an experiment's replicate `k`, shared by its three methods.
pub fn training(master: u64, k: u64) -> u64 {
    mix(&[TAG_TRAIN, master, k])
}

/// Tournament seed of replicate `k`, the same for every stage.
pub fn tournament(master: u64, k: u64) -> u64 {
    mix(&[TAG_TOURNAMENT, master, k])
}

/// Single-agent seed of replicate `k`, the same for every method and stage.
pub fn single(master: u64, k: u64) -> u64 {
    mix(&[TAG_SINGLE, master, k])
}

/// Bootstrap of a tournament's Bradley–Terry ratings.
pub fn ratings_bootstrap(run_seed: u64) -> u64 {
    mix(&[TAG_STATS, run_seed, stats::RATINGS])
}

/// Bootstrap of a single-agent run's `eval_summary.csv`.
pub fn eval_summary_bootstrap(run_seed: u64) -> u64 {
    mix(&[TAG_STATS, run_seed, stats::EVAL_SUMMARY])
}

/// Bootstrap of stage panel `p` (figure order); each cell mixes in its method and stage.
pub fn stage_panel_bootstrap(p: u64) -> u64 {
    mix(&[TAG_STATS, stats::STAGE_PANELS, p])
}

/// A cell of a stage panel: method `m` (legend order) at stage `stage`.
pub fn stage_cell_bootstrap(panel: u64, m: u64, stage: u64) -> u64 {
    mix(&[panel, m, stage])
}

/// `harness stats`: the aggregates of group `g` under `--seed`.
pub fn stats_aggregates_bootstrap(seed: u64, g: u64) -> u64 {
    mix(&[TAG_STATS, seed, stats::STATS_AGGREGATES, g])
}

/// `harness stats`: P(x > y) of groups `x`, `y` under `--seed`.
pub fn stats_improvement_bootstrap(seed: u64, x: u64, y: u64) -> u64 {
    mix(&[TAG_STATS, seed, stats::STATS_IMPROVEMENT, x, y])
}

/// `harness compare`'s leaderboard with `races` races per pairing: the Elo bootstrap, and the
/// root of its other streams.
pub fn leaderboard_bootstrap(races: u64) -> u64 {
    mix(&[TAG_STATS, stats::LEADERBOARD, races])
}

/// The leaderboard's win ratio (`what` 1) or mean score (2) of agent `i`.
pub fn leaderboard_agent_bootstrap(root: u64, i: u64, what: u64) -> u64 {
    mix(&[root, i, what])
}

/// The leaderboard's P(i > j), i < j in label order.
pub fn leaderboard_improvement_bootstrap(root: u64, i: u64, j: u64) -> u64 {
    mix(&[mix(&[root, stats::LEADERBOARD_IMPROVEMENT]), i, j])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plan's values are the derivations it names, written out.
    #[test]
    fn the_streams_are_their_documented_mixes() {
        assert_eq!(track(5, 7), mix(&[0x7472_6163_6b00_0001, 5, 7]) >> 33);
        assert!(track(123, 7) < 1 << 31);
        assert_eq!(agent(1, 2, 3, 4), mix(&[0x6167_656e_7400_0002, 1, 2, 3, 4]));
        assert_eq!(training(0, 2), mix(&[0x7472_6169_6e00_0001, 0, 2]));
        assert_eq!(tournament(0, 2), mix(&[0x746f_7572_6e00_0002, 0, 2]));
        assert_eq!(single(0, 2), mix(&[0x7369_6e67_6c00_0003, 0, 2]));
        let s = 0x7374_6174_7300_0003;
        assert_eq!(ratings_bootstrap(9), mix(&[s, 9, 1]));
        assert_eq!(eval_summary_bootstrap(9), mix(&[s, 9, 2]));
        assert_eq!(stage_panel_bootstrap(1), mix(&[s, 3, 1]));
        assert_eq!(stats_aggregates_bootstrap(9, 4), mix(&[s, 9, 10, 4]));
        assert_eq!(stats_improvement_bootstrap(9, 4, 5), mix(&[s, 9, 11, 4, 5]));
        let root = leaderboard_bootstrap(20);
        assert_eq!(root, mix(&[s, 0xC0, 20]));
        assert_eq!(leaderboard_agent_bootstrap(root, 3, 1), mix(&[root, 3, 1]));
        assert_eq!(
            leaderboard_improvement_bootstrap(root, 0, 2),
            mix(&[mix(&[root, 0x1A]), 0, 2])
        );
        assert_ne!(track(0, 1), track(0, 2));
        assert_ne!(agent(0, 0, 0, 0), agent(0, 0, 0, 1));
        assert_ne!(agent(0, 1, 0, 0), agent(0, 0, 1, 0));
    }
}
