//! Replay of both cars' transitions (`docs/dlc.md#the-three-methods`: training is centralised, the
//! replay holds both cars' images, actions and rewards) and seeded sampling of B sequences of length
//! L.
//!
//! Convention (Dreamer's): index t of an episode holds the observation o_t, the action a_{t−1} that led
//! to it and the reward r_t received for that action; index 0 holds the reset frame, a zero action and a
//! zero reward. The reward head on the state at t predicts r_t. Images are stored as u8 HWC at the
//! network's size (downsampled once, when stored).

use crate::rng::Rng;
use crate::rssm::ACT;
use std::collections::VecDeque;

/// One race, both cars.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Side of the stored images.
    pub size: usize,
    /// obs[car][t]: size·size·3 bytes, HWC.
    pub obs: [Vec<Vec<u8>>; 2],
    /// actions[t][car] in the policy's [−1, 1]³ (a_{t−1}; zeros at t = 0).
    pub actions: Vec<[[f32; ACT]; 2]>,
    /// rewards[t][car] (r_t; zero at t = 0).
    pub rewards: Vec<[f32; 2]>,
}

impl Episode {
    pub fn new(size: usize, first: [Vec<u8>; 2]) -> Self {
        let [a, b] = first;
        Self {
            size,
            obs: [vec![a], vec![b]],
            actions: vec![[[0.0; ACT]; 2]],
            rewards: vec![[0.0; 2]],
        }
    }

    pub fn push(&mut self, obs: [Vec<u8>; 2], actions: [[f32; ACT]; 2], rewards: [f32; 2]) {
        let [a, b] = obs;
        self.obs[0].push(a);
        self.obs[1].push(b);
        self.actions.push(actions);
        self.rewards.push(rewards);
    }

    /// Frames stored (agent steps + 1).
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

/// Block-average a square HWC u8 frame of side `from` down to side `to` (`from` a multiple of `to`).
pub fn downsample(frame: &[u8], from: usize, to: usize) -> Vec<u8> {
    assert_eq!(
        frame.len(),
        from * from * 3,
        "frame must be {from}×{from}×3"
    );
    if from == to {
        return frame.to_vec();
    }
    assert!(
        from.is_multiple_of(to),
        "image size {to} must divide {from}"
    );
    let f = from / to;
    let mut out = vec![0u8; to * to * 3];
    let area = (f * f) as u32;
    for y in 0..to {
        for x in 0..to {
            for c in 0..3 {
                let mut s = 0u32;
                for dy in 0..f {
                    for dx in 0..f {
                        s += frame[((y * f + dy) * from + x * f + dx) * 3 + c] as u32;
                    }
                }
                out[(y * to + x) * 3 + c] = ((s + area / 2) / area) as u8;
            }
        }
    }
    out
}

/// Pixels/255 − 0.5, HWC u8 → CHW f32, appended to `out`.
pub fn push_chw(img: &[u8], size: usize, out: &mut Vec<f32>) {
    for c in 0..3 {
        for p in 0..size * size {
            out.push(img[p * 3 + c] as f32 / 255.0 - 0.5);
        }
    }
}

/// A training batch on the host.
#[derive(Clone, Debug)]
pub struct Batch {
    pub b: usize,
    pub l: usize,
    pub size: usize,
    /// [2, L, B, 3, S, S], normalised.
    pub images: Vec<f32>,
    /// [L, B, 2, 3]: a_{t−1} of both cars.
    pub actions: Vec<f32>,
    /// [2, L, B].
    pub rewards: Vec<f32>,
}

impl Batch {
    /// Splits the B sequences into `k` shards of consecutive sequences (sizes differ by at most one,
    /// the larger first), each a batch of the same layout: the data-parallel train step
    /// (`DlcConfig::grad_shards`).
    pub fn shards(&self, k: usize) -> Vec<Batch> {
        assert!(
            (1..=self.b).contains(&k),
            "{k} shards of {} sequences",
            self.b
        );
        let (l, b) = (self.l, self.b);
        let px = 3 * self.size * self.size;
        let mut lo = 0;
        (0..k)
            .map(|i| {
                let n = b / k + usize::from(i < b % k);
                let hi = lo + n;
                let rows = |per_row: usize, outer: usize, data: &[f32]| -> Vec<f32> {
                    let mut out = Vec::with_capacity(outer * n * per_row);
                    for o in 0..outer {
                        let base = o * b * per_row;
                        out.extend_from_slice(&data[base + lo * per_row..base + hi * per_row]);
                    }
                    out
                };
                let shard = Batch {
                    b: n,
                    l,
                    size: self.size,
                    images: rows(px, 2 * l, &self.images),
                    actions: rows(2 * ACT, l, &self.actions),
                    rewards: rows(1, 2 * l, &self.rewards),
                };
                lo = hi;
                shard
            })
            .collect()
    }
}

/// The newest `capacity` episodes.
#[derive(Clone, Debug, Default)]
pub struct Replay {
    pub episodes: VecDeque<Episode>,
    pub capacity: usize,
}

impl Replay {
    pub fn new(capacity: usize) -> Self {
        Self {
            episodes: VecDeque::new(),
            capacity,
        }
    }

    pub fn add(&mut self, e: Episode) {
        self.episodes.push_back(e);
        while self.episodes.len() > self.capacity {
            self.episodes.pop_front();
        }
    }

    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    /// B sequences of length L: episode uniform over stored episodes long enough, start uniform
    /// (Dreamer v1's sampling). Panics if no episode has L frames (validated by the config).
    pub fn sample(&self, b: usize, l: usize, rng: &mut Rng) -> Batch {
        let ok: Vec<&Episode> = self.episodes.iter().filter(|e| e.len() >= l).collect();
        assert!(!ok.is_empty(), "no episode in replay has {l} frames");
        let size = ok[0].size;
        let picks: Vec<(usize, usize)> = (0..b)
            .map(|_| {
                let e = rng.below(ok.len());
                let s = rng.below(ok[e].len() - l + 1);
                (e, s)
            })
            .collect();
        let mut images = Vec::with_capacity(2 * l * b * 3 * size * size);
        for car in 0..2 {
            for t in 0..l {
                for &(e, s) in &picks {
                    push_chw(&ok[e].obs[car][s + t], size, &mut images);
                }
            }
        }
        let mut actions = Vec::with_capacity(l * b * 2 * ACT);
        for t in 0..l {
            for &(e, s) in &picks {
                for car in 0..2 {
                    actions.extend_from_slice(&ok[e].actions[s + t][car]);
                }
            }
        }
        let mut rewards = Vec::with_capacity(2 * l * b);
        for car in 0..2 {
            for t in 0..l {
                for &(e, s) in &picks {
                    rewards.push(ok[e].rewards[s + t][car]);
                }
            }
        }
        Batch {
            b,
            l,
            size,
            images,
            actions,
            rewards,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsample_block_means() {
        let mut f = vec![0u8; 6 * 6 * 3];
        for (i, v) in f.iter_mut().enumerate() {
            *v = (i % 251) as u8;
        }
        let d = downsample(&f, 6, 2);
        // pixel (0,0) channel 0 averages the 3×3 block at rows 0..3, cols 0..3
        let mut s = 0u32;
        for y in 0..3 {
            for x in 0..3 {
                s += f[(y * 6 + x) * 3] as u32;
            }
        }
        assert_eq!(d[0] as u32, (s + 4) / 9);
        assert_eq!(downsample(&f, 6, 6), f);
    }

    #[test]
    fn shards_hold_the_batch_sequences_in_order() {
        let (l, b, size) = (3, 5, 2);
        let px = 3 * size * size;
        let batch = Batch {
            b,
            l,
            size,
            images: (0..2 * l * b * px).map(|i| i as f32).collect(),
            actions: (0..l * b * 2 * ACT).map(|i| i as f32).collect(),
            rewards: (0..2 * l * b).map(|i| i as f32).collect(),
        };
        let sh = batch.shards(2);
        assert_eq!((sh[0].b, sh[1].b), (3, 2));
        // Sequence j of shard i is sequence (offset_i + j) of the batch, in every array.
        for (i, s) in sh.iter().enumerate() {
            let off = [0, 3][i];
            for o in 0..2 * l {
                for j in 0..s.b {
                    assert_eq!(
                        s.images[(o * s.b + j) * px..(o * s.b + j + 1) * px],
                        batch.images[(o * b + off + j) * px..(o * b + off + j + 1) * px]
                    );
                    assert_eq!(s.rewards[o * s.b + j], batch.rewards[o * b + off + j]);
                }
            }
            for t in 0..l {
                for j in 0..s.b {
                    let w = 2 * ACT;
                    assert_eq!(
                        s.actions[(t * s.b + j) * w..(t * s.b + j + 1) * w],
                        batch.actions[(t * b + off + j) * w..(t * b + off + j + 1) * w]
                    );
                }
            }
        }
        assert_eq!(batch.shards(1)[0].images, batch.images);
    }

    #[test]
    fn sampling_is_seeded_and_shaped() {
        let mut r = Replay::new(2);
        for k in 0..3u8 {
            let mut e = Episode::new(2, [vec![k; 12], vec![k + 10; 12]]);
            for t in 0..9 {
                e.push(
                    [vec![k; 12], vec![k + 10; 12]],
                    [[t as f32 / 10.0; 3], [0.5; 3]],
                    [1.0, -1.0],
                );
            }
            r.add(e);
        }
        assert_eq!(r.len(), 2);
        let a = r.sample(4, 5, &mut Rng::new(1));
        let b = r.sample(4, 5, &mut Rng::new(1));
        assert_eq!(a.images, b.images);
        assert_eq!(a.images.len(), 2 * 5 * 4 * 3 * 4);
        assert_eq!(a.actions.len(), 5 * 4 * 2 * 3);
        assert_eq!(a.rewards.len(), 2 * 5 * 4);
        // episode 0 (k = 0) was dropped: car 0 images are 1 or 2.
        assert!(
            a.images[..5 * 4 * 12]
                .iter()
                .all(|&v| v == 1.0 / 255.0 - 0.5 || v == 2.0 / 255.0 - 0.5)
        );
    }
}
