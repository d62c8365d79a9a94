//! gym 0.17 seeding (docs/env.md#seeding-and-rng): SHA-512 of the decimal seed → MT19937
//! `init_by_array` → 53-bit uniforms. Only track generation draws from this stream; everything else
//! random in the env comes from the env's own ChaCha generator (see `crate::env`).

use rand_mt::Mt;
use sha2::{Digest, Sha512};

/// `seeding.hash_seed(seed)` of gym 0.17: the first 8 bytes of SHA-512 of the decimal string, read
/// little-endian. (gym's padding quirk appends a zero word, which adds nothing.)
pub fn hash_seed(seed: u64) -> u64 {
    let digest = Sha512::digest(seed.to_string().as_bytes());
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    u64::from_le_bytes(first)
}

/// `_int_list_from_bigint`: uint32 words, lowest first, no leading zero words; 0 becomes [0].
pub fn int_list_from_bigint(mut v: u64) -> Vec<u32> {
    if v == 0 {
        return vec![0];
    }
    let mut words = Vec::with_capacity(2);
    while v > 0 {
        words.push(v as u32);
        v >>= 32;
    }
    words
}

/// MT19937 keys that `seeding.np_random(seed)` hands to `RandomState.seed` (check values in
/// docs/env.md#seeding-and-rng).
pub fn gym_keys(seed: u64) -> Vec<u32> {
    int_list_from_bigint(hash_seed(seed))
}

/// numpy's legacy `RandomState` as far as the track needs it: `random_sample` and `uniform`.
#[derive(Clone)]
pub struct GymRng {
    mt: Mt,
}

impl GymRng {
    /// `seeding.np_random(seed)`; seeds are non-negative integers, reduced mod 2^64 by gym, which a
    /// `u64` already is.
    pub fn new(seed: u64) -> Self {
        Self {
            mt: Mt::new_with_key(gym_keys(seed)),
        }
    }

    /// `genrand_res53`: two 32-bit outputs per draw.
    pub fn random_sample(&mut self) -> f64 {
        let a = (self.mt.next_u32() >> 5) as f64;
        let b = (self.mt.next_u32() >> 6) as f64;
        (a * 67108864.0 + b) / 9007199254740992.0
    }

    /// `uniform(lo, hi)` = lo + (hi − lo)·r.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.random_sample()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_match_gym() {
        assert_eq!(gym_keys(0), vec![0x20a0bc31, 0x1278eb94]);
        assert_eq!(gym_keys(1), vec![0xa34eff4d, 0x23a8f040]);
        assert_eq!(gym_keys(42), vec![0xe97cca39, 0x699fc6ec]);
        assert_eq!(int_list_from_bigint(0), vec![0]);
        assert_eq!(int_list_from_bigint(5), vec![5]);
    }

    #[test]
    fn first_samples_match_numpy() {
        let mut r = GymRng::new(0);
        let expect = [
            0.05436005625078322,
            0.9653909372423204,
            0.6326909455841033,
            0.2900173438477083,
        ];
        for e in expect {
            assert_eq!(r.random_sample(), e);
        }
    }
}
