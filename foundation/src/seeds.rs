//! The seed plan: every seed mcr-bench draws (a track, an agent's reset, a training, a bootstrap,
//! the trainer's streams) is one of the named streams below, each a fixed derivation of its indices
//! (the table of docs/protocol.md#seeds and docs/statistics.md#determinism-of-the-bootstrap). The
//! functions name the derivations the code has always used, so no value changes.
//!
//! Two derivations underlie them. [`mix`]`(&[a, b, c, …])` folds the words left to right through
//! SplitMix64's finaliser: `h = 0x6A09E667F3BCC908` (√2 fraction, an arbitrary non-zero start);
//! for each word `w`: `h = splitmix64(h ^ w)` where `splitmix64(z) = finalise(z + 0x9E3779B97F4A7C15)`
//! and `finalise` is Stafford's variant 13 (`(z ^ z>>30)·0xBF58476D1CE4E5B9`,
//! `(z ^ z>>27)·0x94D049BB133111EB`, `z ^ z>>31`). Order and word count matter, so each stream leads
//! with a domain tag. The trainer's streams ([`trainer`]) are
//! `splitmix64(splitmix64(splitmix64(master) ^ fnv1a(purpose)) ^ index)`, one [`Purpose`] each.

/// SplitMix64 (Steele, Lea & Flood 2014): one step from state `z`.
pub fn splitmix64(z: u64) -> u64 {
    let mut z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a (64-bit) of a byte string: turns a purpose name into a seed word, and checksums
/// checkpoint files.
pub fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Derives a seed from a sequence of words (see the module docs).
pub fn mix(words: &[u64]) -> u64 {
    words
        .iter()
        .fold(0x6A09_E667_F3BC_C908, |h, &w| splitmix64(h ^ w))
}

/// A uniform f64 in [0, 1) from 53 random bits.
pub fn unit_f64(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Domain tags of [`mix`], so no two streams coincide.
const TAG_TRACK: u64 = 0x7472_6163_6b00_0001; // "track"
const TAG_AGENT: u64 = 0x6167_656e_7400_0002; // "agent"
const TAG_STATS: u64 = 0x7374_6174_7300_0003; // "stats"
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

/// The random agent's stream for a race: its own `seed=` parameter and the reset seed the harness
/// gives it.
pub fn random_agent(own: u64, reset: u64) -> u64 {
    mix(&[own, reset])
}

/// What a trainer stream seeds; its name is the word hashed into the seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// The networks' initial weights (index 0).
    Init,
    /// The env reset seed of training race k.
    Track,
    /// The acting noise of training race k.
    Explore,
    /// Replay sampling after race k.
    Sample,
    /// Reparameterisation noise of the train steps after race k.
    Noise,
    /// The random actions of prefill race k.
    Prefill,
    /// The env reset seed of prefill race k.
    PrefillTrack,
}

impl Purpose {
    pub const ALL: [Purpose; 7] = [
        Purpose::Init,
        Purpose::Track,
        Purpose::Explore,
        Purpose::Sample,
        Purpose::Noise,
        Purpose::Prefill,
        Purpose::PrefillTrack,
    ];

    /// The word hashed into the seed (docs/dlc.md's names for the streams).
    pub fn name(self) -> &'static str {
        match self {
            Purpose::Init => "init",
            Purpose::Track => "track",
            Purpose::Explore => "explore",
            Purpose::Sample => "sample",
            Purpose::Noise => "noise",
            Purpose::Prefill => "prefill",
            Purpose::PrefillTrack => "prefill-track",
        }
    }
}

/// The seed of a training's stream `purpose` at `index` (a race, or 0 for the weights), under the
/// training's master seed.
pub fn trainer(master: u64, purpose: Purpose, index: u64) -> u64 {
    splitmix64(splitmix64(splitmix64(master) ^ fnv1a(purpose.name().as_bytes())) ^ index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_match_their_published_vectors() {
        // SplitMix64 seeded with 0: first output is the published 0xE220A8397B1DCDAF.
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_ne!(mix(&[1, 2]), mix(&[2, 1]));
        assert_ne!(mix(&[0]), mix(&[0, 0]));
        assert_eq!(mix(&[7, 8, 9]), mix(&[7, 8, 9]));
        assert!(unit_f64(u64::MAX) < 1.0);
        // FNV-1a's published test vectors.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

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

    /// Values computed outside Rust (a Python rewrite of the two derivations), so a change to
    /// either shows here before it shows in a reference row.
    #[test]
    fn the_streams_keep_their_values() {
        assert_eq!(track(0, 0), 0x6e75_f7ff);
        assert_eq!(agent(1, 2, 3, 4), 0x5325_5984_5939_1522);
        assert_eq!(training(0, 2), 0x7787_af45_2797_b310);
        assert_eq!(random_agent(3, 9), 0xb995_4185_9931_777e);
        let want = [
            0x9fed_ccd3_5a77_c40b,
            0x5c9d_9364_46ca_07e8,
            0x5536_b474_6873_5764,
            0x0b29_50e2_747a_7122,
            0xda8a_0051_57a8_55e4,
            0xb904_ba57_fcb5_b7e3,
            0x1c54_9513_80da_f30b,
        ];
        for (p, w) in Purpose::ALL.into_iter().zip(want) {
            assert_eq!(trainer(7, p, 3), w, "{p:?}");
        }
        assert_ne!(trainer(1, Purpose::Track, 0), trainer(1, Purpose::Track, 1));
        assert_ne!(trainer(1, Purpose::Track, 0), trainer(2, Purpose::Track, 0));
    }
}
