//! The trainer's random numbers. No global RNG: every stream is a ChaCha8 generator seeded from
//! (master seed, purpose, index) by the seed plan ([`foundation::seeds::trainer`]), so any race or
//! train step can be recomputed anywhere (docs/protocol.md#seeds).
//!
//! Because every stream is re-derived at race boundaries, and checkpoints are taken only at race
//! boundaries, a checkpoint's RNG state is exactly (master seed, race index): nothing else to store.

pub use foundation::seeds::Purpose;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

/// A seeded stream with the samplers the agent needs.
#[derive(Clone, Debug)]
pub struct Rng(ChaCha8Rng);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(ChaCha8Rng::seed_from_u64(seed))
    }

    /// The trainer's stream `purpose` at `index` under master seed `master`.
    pub fn derived(master: u64, purpose: Purpose, index: u64) -> Self {
        Self::new(foundation::seeds::trainer(master, purpose, index))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1) with 53 bits.
    pub fn uniform(&mut self) -> f64 {
        foundation::seeds::unit_f64(self.0.next_u64())
    }

    /// Uniform integer in [0, n) (rejection-free multiply-shift; bias < 2⁻³² for our n).
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0);
        (((self.0.next_u64() >> 32) * n as u64) >> 32) as usize
    }

    /// Fills `out` with standard normals (Box–Muller, both outputs used).
    pub fn fill_normal(&mut self, out: &mut [f32]) {
        let mut i = 0;
        while i < out.len() {
            let u1 = 1.0 - self.uniform(); // (0, 1]
            let u2 = self.uniform();
            let r = (-2.0 * u1.ln()).sqrt();
            let t = std::f64::consts::TAU * u2;
            out[i] = (r * t.cos()) as f32;
            if i + 1 < out.len() {
                out[i + 1] = (r * t.sin()) as f32;
            }
            i += 2;
        }
    }

    pub fn normals(&mut self, n: usize) -> Vec<f32> {
        let mut v = vec![0.0; n];
        self.fill_normal(&mut v);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_have_unit_moments() {
        let v = Rng::new(3).normals(100_001);
        let m = v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
        let s = v.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(m.abs() < 0.01 && (s - 1.0).abs() < 0.02, "{m} {s}");
    }
}
