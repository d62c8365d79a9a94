//! Micro-benchmark behind `dlc::kernels::conv`: burn's own conv layers against the rearranged forms the
//! encoder and decoder use, forward + backward, with the largest output difference.
//!
//! `convbench N C_IN SIDE C_OUT K S`: a transposed conv (the decoder's last layer in `quick` `dlc`:
//! `1152 8 14 3 6 2`). `convbench conv N C_IN SIDE C_OUT K S`: a conv (the encoder's first layer in
//! `quick`: `conv 384 3 32 8 4 2`). `gemm N C_IN SIDE C_OUT K S [PAD]` and `gemm-t N C_IN SIDE C_OUT K S`:
//! a conv or transposed conv by `dlc::kernels::conv_gemm`'s kernels against burn's (config `gemm_convs`). Run with `RAYON_NUM_THREADS=1` to compare on one core.
use burn::nn::conv::{Conv2dConfig, ConvTranspose2dConfig};
use burn::tensor::ops::{ConvOptions, ConvTransposeOptions};
use burn::tensor::{Distribution, Tensor};
use dlc::kernels::conv::{space_to_depth_conv, subpixel_deconv};
use dlc::kernels::conv_gemm::{conv_transpose2d, conv2d};
use std::time::Instant;

/// Times `f` (forward, loss against a fixed random gradient, backward) four times.
fn time(name: &str, x: &Tensor<4>, f: &dyn Fn(Tensor<4>) -> Tensor<4>) -> Tensor<4> {
    let y = f(x.clone());
    let g: Tensor<4> = Tensor::random(y.dims(), Distribution::Normal(0.0, 1.0), &x.device());
    let mut best = f64::INFINITY;
    for _ in 0..4 {
        let t0 = Instant::now();
        let _ = (f(x.clone()) * g.clone()).sum().backward();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    println!("{name}: {:.1} ms (best of 4)", best * 1e3);
    y
}

fn main() {
    dlc::alloc::keep_freed_memory();
    let a: Vec<String> = std::env::args().skip(1).collect();
    let mode = a.first().map(String::as_str).unwrap_or("");
    let is_conv = mode == "conv";
    let named = matches!(mode, "conv" | "gemm" | "gemm-t");
    let n: Vec<usize> = a[usize::from(named)..]
        .iter()
        .map(|s| s.parse().expect("numbers: N C_IN SIDE C_OUT K S"))
        .collect();
    let (b, cin, side, cout, k, s) = (n[0], n[1], n[2], n[3], n[4], n[5]);
    let d = dlc::default_device();
    let x: Tensor<4> =
        Tensor::random([b, cin, side, side], Distribution::Normal(0.0, 1.0), &d).require_grad();
    let (ours, burns) = if mode == "gemm" {
        let pad = n.get(6).copied().unwrap_or(0);
        let w: Tensor<4> =
            Tensor::random([cout, cin, k, k], Distribution::Normal(0.0, 0.1), &d).require_grad();
        let o = ConvOptions::new([s, s], [pad, pad], [1, 1], 1);
        let f = |gemm| {
            let (w, o) = (w.clone(), o.clone());
            move |x| conv2d(x, w.clone(), None, o.clone(), gemm)
        };
        (
            time("conv_gemm", &x, &f(true)),
            time("burn conv2d", &x, &f(false)),
        )
    } else if mode == "gemm-t" {
        let w: Tensor<4> =
            Tensor::random([cin, cout, k, k], Distribution::Normal(0.0, 0.1), &d).require_grad();
        let o = ConvTransposeOptions::new([s, s], [0, 0], [0, 0], [1, 1], 1);
        let f = |gemm| {
            let (w, o) = (w.clone(), o.clone());
            move |x| conv_transpose2d(x, w.clone(), None, o.clone(), gemm)
        };
        (
            time("conv_gemm", &x, &f(true)),
            time("burn conv_transpose2d", &x, &f(false)),
        )
    } else if is_conv {
        let c = Conv2dConfig::new([cin, cout], [k, k])
            .with_stride([s, s])
            .init(&d);
        (
            time("space-to-depth", &x, &|x| space_to_depth_conv(&c, x, false)),
            time("burn conv2d", &x, &|x| c.forward(x)),
        )
    } else {
        let c = ConvTranspose2dConfig::new([cin, cout], [k, k])
            .with_stride([s, s])
            .init(&d);
        (
            time("sub-pixel", &x, &|x| subpixel_deconv(&c, x, false)),
            time("burn conv_transpose2d", &x, &|x| c.forward(x)),
        )
    };
    let diff = (ours - burns).abs().max().into_scalar::<f32>();
    println!("max output difference {diff}");
}
