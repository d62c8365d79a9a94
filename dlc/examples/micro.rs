//! Micro-benchmarks of the building blocks (profiling only).
use burn::tensor::{Distribution, Tensor};
use dlc::config::conv_geometry;
use dlc::nets::{Decoder, Encoder, GruCell, Mlp};
use std::time::Instant;
fn t<F: FnMut()>(name: &str, mut f: F) {
    f();
    let t0 = Instant::now();
    for _ in 0..3 {
        f();
    }
    println!("{name}: {:.4}s", t0.elapsed().as_secs_f64() / 3.0);
}
fn main() {
    let d = dlc::default_device();
    let size: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(32);
    let n: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(384);
    let depth: usize = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let (enc, dec) = conv_geometry(size).unwrap();
    let e = Encoder::new(depth, &enc, &d);
    let dc = Decoder::new(80, depth, &dec, &d);
    let x: Tensor<4> = Tensor::random([n, 3, size, size], Distribution::Uniform(-0.5, 0.5), &d);
    let f: Tensor<2> = Tensor::random([n, 80], Distribution::Normal(0.0, 1.0), &d);
    t("encoder fwd", || {
        let _ = e.forward(x.clone()).sum().into_scalar::<f32>();
    });
    t("encoder fwd+bwd", || {
        let _ = e.forward(x.clone()).sum().backward();
    });
    t("decoder fwd", || {
        let _ = dc.forward(f.clone()).sum().into_scalar::<f32>();
    });
    t("decoder fwd+bwd", || {
        let _ = dc.forward(f.clone()).sum().backward();
    });
    let g = GruCell::new(128, 128, &d);
    let m = Mlp::new(&[128, 128, 32], false, &d);
    let h: Tensor<2> = Tensor::random([n, 128], Distribution::Normal(0.0, 1.0), &d);
    t("16 gru+mlp steps fwd+bwd", || {
        let mut s = h.clone();
        let mut acc = vec![];
        for _ in 0..16 {
            s = g.forward(h.clone(), s);
            acc.push(m.forward(s.clone()));
        }
        let _ = Tensor::cat(acc, 0).sum().backward();
    });
}
