//! `harness bench-train`: seconds per train step (model + behaviour update) and per acting step, on
//! synthetic replay data (the timing does not depend on pixel values), for any method and preset, held
//! against the step's FLOPs and this machine's GEMM peak (`harness bench-gemm`).

use crate::agent::{Policy, Racer, View};
use crate::config::DlcConfig;
use crate::flops::StepFlops;
use crate::profile::{Phases, profile_step};
use crate::replay::{Episode, Replay};
use crate::rng::Rng;
use crate::train::Trainer;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub method: String,
    pub preset: String,
    /// `cpu` or `wgpu` (`docs/dlc.md#devices`).
    pub device: String,
    pub threads: usize,
    pub params: usize,
    pub batch: usize,
    /// Config `grad_shards`: the data-parallel shards of each batch.
    pub grad_shards: usize,
    /// Config `fused_gru`: the GRU gates as one autodiff node.
    pub fused_gru: bool,
    /// Config `simd_math`: the ELU's and the gates' exponentials eight lanes at a time.
    pub simd_math: bool,
    /// Config `gemm_convs`: the conv layers as im2col / col2im + GEMM.
    pub gemm_convs: bool,
    /// Config `direct_convs`: the image layers without the space-to-depth / sub-pixel rearrangement.
    pub direct_convs: bool,
    pub seq_len: usize,
    pub horizon: usize,
    pub image_size: usize,
    pub train_steps_timed: usize,
    /// Median seconds per train step (model + behaviour update).
    pub train_step_s: f64,
    pub train_step_min_s: f64,
    /// Median seconds per acting step of two cars (one batched forward).
    pub act_step_s: f64,
    pub peak_rss_mb: f64,
    /// Matrix-product FLOPs of one train step, counted from the networks' shapes
    /// (`docs/dlc.md#the-train-steps-flops`), and by part.
    pub flops: f64,
    pub flops_by_part: StepFlops,
    /// `flops` over the median step time.
    pub gflops_per_s: f64,
    /// This machine's f32 GEMM peak on the benchmark's threads, measured in the same run
    /// ([`sgemm_peak`]).
    pub sgemm_peak_gflops: f64,
    /// The step's limit: its FLOPs at the GEMM peak.
    pub limit_s: f64,
    /// The median step time as a multiple of `limit_s`.
    pub multiple_of_limit: f64,
    /// With `--profile`: milliseconds per step by phase, over `steps` more steps run phase by phase
    /// (`profile::profile_step`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phases: Option<Phases>,
    /// The last step's model loss, every digit: equal on any thread count (the step's result does not
    /// depend on it), so two runs of the benchmark check that as well.
    pub final_model_loss: f64,
}

/// A GEMM peak measurement: the best rate of f32 products `n`×`n`×`n` on `threads` threads.
#[derive(Clone, Debug, Serialize)]
pub struct GemmPeak {
    pub threads: usize,
    /// The side of the square product that ran fastest.
    pub n: usize,
    pub gflops: f64,
    /// (side, GFLOP/s) of every size measured.
    pub by_size: Vec<(usize, f64)>,
}

/// This machine's f32 GEMM peak on `threads` threads, with the GEMM the project uses (the `gemm`
/// crate, burn-flex's matmul and `kernels::conv_gemm`'s): the best GFLOP/s over square products of
/// side 256 to 2048, each repeated for about 0.2 s.
pub fn sgemm_peak(threads: usize) -> GemmPeak {
    let threads = threads.max(1);
    let run = || {
        let mut best = GemmPeak {
            threads,
            n: 0,
            gflops: 0.0,
            by_size: vec![],
        };
        for n in [256, 512, 1024, 2048] {
            let a: Vec<f32> = (0..n * n).map(|i| ((i % 17) as f32 - 8.0) / 8.0).collect();
            let b: Vec<f32> = (0..n * n).map(|i| ((i % 13) as f32 - 6.0) / 6.0).collect();
            let mut c = vec![0f32; n * n];
            let par = if threads == 1 {
                gemm::Parallelism::None
            } else {
                gemm::Parallelism::Rayon(threads)
            };
            let once = |c: &mut [f32]| {
                // SAFETY: a, b and c are n×n row-major buffers that outlive the call.
                unsafe {
                    gemm::gemm(
                        n,
                        n,
                        n,
                        c.as_mut_ptr(),
                        1,
                        n as isize,
                        false,
                        a.as_ptr(),
                        1,
                        n as isize,
                        b.as_ptr(),
                        1,
                        n as isize,
                        0.0,
                        1.0,
                        false,
                        false,
                        false,
                        par,
                    )
                }
            };
            once(&mut c);
            let start = Instant::now();
            let mut reps = 0;
            let mut fastest = f64::INFINITY;
            while reps < 3 || start.elapsed().as_secs_f64() < 0.2 {
                let t0 = Instant::now();
                once(&mut c);
                fastest = fastest.min(t0.elapsed().as_secs_f64());
                reps += 1;
            }
            let gflops = 2.0 * (n * n * n) as f64 / fastest / 1e9;
            best.by_size.push((n, gflops));
            if gflops > best.gflops {
                (best.n, best.gflops) = (n, gflops);
            }
        }
        best
    };
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(run),
        Err(_) => run(),
    }
}

fn peak_rss_mb() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map(|kb| kb / 1024.0)
        .unwrap_or(0.0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// A replay of random frames long enough for one batch.
pub fn synthetic_replay(cfg: &DlcConfig, rng: &mut Rng) -> Replay {
    let s = cfg.image_size;
    let mut r = Replay::new(4);
    for _ in 0..2 {
        let frame = |rng: &mut Rng| {
            (0..s * s * 3)
                .map(|_| (rng.next_u64() & 255) as u8)
                .collect::<Vec<u8>>()
        };
        let mut e = Episode::new(s, [frame(rng), frame(rng)]);
        for _ in 0..cfg.seq_len + 4 {
            let a = [
                [rng.uniform() as f32 * 2.0 - 1.0; 3],
                [rng.uniform() as f32 * 2.0 - 1.0; 3],
            ];
            e.push(
                [frame(rng), frame(rng)],
                a,
                [rng.uniform() as f32, rng.uniform() as f32],
            );
        }
        r.add(e);
    }
    r
}

/// Times `steps` train steps (after one warm-up) and 50 acting steps; with `profile`, then `steps`
/// more train steps phase by phase.
pub fn bench_train(
    cfg: &DlcConfig,
    steps: usize,
    profile: bool,
    device: burn::tensor::Device,
) -> BenchResult {
    let mut rng = Rng::new(cfg.seed);
    let replay = synthetic_replay(cfg, &mut rng);
    let mut tr = Trainer::new(cfg.clone(), device.clone());
    let mut times = vec![];
    let mut final_model_loss = f64::NAN;
    for i in 0..steps + 1 {
        let batch = replay.sample(cfg.batch, cfg.seq_len, &mut rng);
        let t0 = Instant::now();
        let m = tr.train_step(&batch, &mut rng);
        let dt = t0.elapsed().as_secs_f64();
        eprintln!(
            "bench step {i}: {dt:.3}s model_loss {:.2}",
            m.losses.model_loss
        );
        final_model_loss = m.losses.model_loss;
        if i > 0 {
            times.push(dt);
        }
    }
    let phases = profile.then(|| {
        let mut p = Phases::default();
        for _ in 0..steps {
            let batch = replay.sample(cfg.batch, cfg.seq_len, &mut rng);
            profile_step(&mut tr, &batch, &mut rng, &mut p);
        }
        p.per_step(steps)
    });
    let mut racer = Racer::new(
        Policy::new(cfg, &device, &tr.nets.world, &tr.nets.actor),
        2,
        true,
    );
    let frame: Vec<u8> = (0..96 * 96 * 3).map(|i| (i % 253) as u8).collect();
    let mut at = vec![];
    for _ in 0..51 {
        let t0 = Instant::now();
        let views = [
            View {
                own: &frame,
                opponent: Some((&frame, [0.0; 3])),
            },
            View {
                own: &frame,
                opponent: Some((&frame, [0.0; 3])),
            },
        ];
        racer.act(&views, &mut rng);
        at.push(t0.elapsed().as_secs_f64());
    }
    at.remove(0);
    let threads = rayon::current_num_threads();
    let flops = StepFlops::of(cfg);
    let peak = sgemm_peak(threads);
    let train_step_s = median(times.clone());
    let limit_s = flops.total / (peak.gflops * 1e9);
    BenchResult {
        method: cfg.method.name().into(),
        preset: cfg.preset.clone(),
        device: cfg.device.name().into(),
        threads,
        params: tr.nets.num_params(),
        batch: cfg.batch,
        grad_shards: cfg.grad_shards,
        fused_gru: cfg.fused_gru,
        simd_math: cfg.simd_math,
        gemm_convs: cfg.gemm_convs,
        direct_convs: cfg.direct_convs,
        seq_len: cfg.seq_len,
        horizon: cfg.horizon,
        image_size: cfg.image_size,
        train_steps_timed: times.len(),
        train_step_min_s: times.iter().cloned().fold(f64::INFINITY, f64::min),
        train_step_s,
        act_step_s: median(at),
        peak_rss_mb: peak_rss_mb(),
        flops: flops.total,
        flops_by_part: flops,
        gflops_per_s: flops.total / train_step_s / 1e9,
        sgemm_peak_gflops: peak.gflops,
        limit_s,
        multiple_of_limit: train_step_s / limit_s,
        phases,
        final_model_loss,
    }
}
