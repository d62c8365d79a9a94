//! The one seed-derivation function of mcr-bench: the seeds of everything derive from (master seed,
//! unit, race index) through it, as documented here.
//!
//! `mix(&[a, b, c, …])` folds the words left to right through SplitMix64's finaliser:
//! `h = 0x6A09E667F3BCC908` (√2 fraction, an arbitrary non-zero start); for each word `w`:
//! `h = splitmix64(h ^ w)` where `splitmix64(z) = finalise(z + 0x9E3779B97F4A7C15)` and
//! `finalise` is Stafford's variant 13 (`(z ^ z>>30)·0xBF58476D1CE4E5B9`, `(z ^ z>>27)·0x94D049BB133111EB`,
//! `z ^ z>>31`). Order matters (`mix(&[1, 2]) ≠ mix(&[2, 1])`) and the word count matters, so
//! callers lead with a domain tag (e.g. `TAG_TRACK`) to keep different uses apart.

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values() {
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
}
