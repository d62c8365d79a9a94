//! Per-layer timings of the decoder (profiling only).
use burn::nn::conv::ConvTranspose2dConfig;
use burn::tensor::{Distribution, Tensor};
use std::time::Instant;
fn main() {
    let d = dlc::default_device();
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1152);
    let depth: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let sz: usize = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(32);
    let layers: Vec<(usize, usize, usize, usize, usize, usize)> = if sz == 33 {
        vec![
            (32 * depth, 4 * depth, 1, 2, 1, 0),
            (4 * depth, 2 * depth, 2, 4, 2, 0),
            (2 * depth, depth, 6, 4, 2, 0),
            (depth, 3, 14, 6, 2, 0),
        ]
    } else if sz == 32 {
        vec![
            (32 * depth, 4 * depth, 1, 5, 2, 0),
            (4 * depth, 2 * depth, 5, 5, 2, 0),
            (2 * depth, depth, 13, 6, 2, 0),
            (depth, 3, 30, 3, 1, 0),
        ]
    } else {
        vec![
            (32 * depth, 4 * depth, 1, 5, 2, 0),
            (4 * depth, 2 * depth, 5, 5, 2, 0),
            (2 * depth, depth, 13, 6, 2, 1),
            (depth, 3, 31, 6, 3, 0),
        ]
    };
    for (ci, co, hin, k, s, op) in layers {
        let l = ConvTranspose2dConfig::new([ci, co], [k, k])
            .with_stride([s, s])
            .with_padding_out([op, op])
            .init(&d);
        let x: Tensor<4> =
            Tensor::random([n, ci, hin, hin], Distribution::Normal(0.0, 1.0), &d).require_grad();
        let _ = l.forward(x.clone()).sum().backward();
        let t0 = Instant::now();
        let y = l.forward(x.clone());
        let _ = y.clone().sum().into_scalar::<f32>();
        let t1 = Instant::now();
        let _ = y.sum().backward();
        let t2 = Instant::now();
        println!(
            "deconv {ci}->{co} in {hin} k{k} s{s}: fwd {:.4} bwd {:.4}",
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64()
        );
    }
}
