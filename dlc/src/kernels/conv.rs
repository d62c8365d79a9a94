//! The two image-side layers (the encoder's first conv, the decoder's last transposed conv) in a form
//! that burn-flex runs faster: the same maths, rearranged so the 3 image channels are not the conv's
//! channel count.
//!
//! *Why:* burn-flex 0.22 sends a conv with ≤ 4 input channels down a direct "small-channel" loop
//! (`conv_plane_accumulate`) and runs a strided transposed conv's backward as a dilated conv; on the
//! encoder's 3 → d conv and the decoder's d → 3 transposed conv these were the two largest items in
//! the train step's profile. Folding the stride into channels makes both a stride-1 conv with s²·3
//! channels, which burn-flex runs as im2col + gemm. Only these two layers are rearranged: on the inner
//! layers (≥ 8 channels) the rearranged form is slower
//! (`docs/experiments.md#space-to-depth-and-sub-pixel-convs`).
//!
//! Parameters keep burn's `Conv2d` / `ConvTranspose2d` layout, so checkpoints and initialisation are
//! unchanged; the outputs and gradients equal burn's own ops up to float rounding (tests below).

use crate::kernels::conv_gemm::conv2d;
use burn::nn::conv::{Conv2d, ConvTranspose2d};
use burn::tensor::Tensor;
use burn::tensor::ops::ConvOptions;

/// `conv` applied to `x` [N, C, H, W] (valid padding, no dilation, one group) by space-to-depth:
/// the input is cut into s×s phases stacked as channels, the kernel is padded with zeros to a
/// multiple of s and cut the same way, and a stride-1 conv over the phases gives the same output.
/// `gemm`: by `conv_gemm`'s kernels (config `gemm_convs`).
pub fn space_to_depth_conv(conv: &Conv2d, x: Tensor<4>, gemm: bool) -> Tensor<4> {
    let [co, c, kh, kw] = conv.weight.dims();
    let (w6, s, m) = kernel_phases(conv.weight.val(), conv.stride, "space_to_depth_conv");
    let [n, _, h, wd] = x.dims();
    let (oh, ow) = ((h - kh) / s + 1, (wd - kw) / s + 1);
    // Rows the output reads: (o − 1)·s + m·s with the padded kernel; crop or zero-pad to that.
    let (nh, nw) = ((oh - 1) * s + m * s, (ow - 1) * s + m * s);
    let x = fit(x, [nh, nw]);
    let x6: Tensor<6> = x.reshape([n, c, nh / s, s, nw / s, s]);
    let xs = x6
        .permute([0, 1, 3, 5, 2, 4])
        .reshape([n, c * s * s, nh / s, nw / s]);
    let ws = w6
        .permute([0, 1, 3, 5, 2, 4])
        .reshape([co, c * s * s, m, m]);
    let bias = conv.bias.as_ref().map(|b| b.val());
    conv2d(
        xs,
        ws,
        bias,
        ConvOptions::new([1, 1], [0, 0], [1, 1], 1),
        gemm,
    )
}

/// `deconv` applied to `x` [N, C, H, W] (no padding, no dilation, one group) as a sub-pixel conv: each
/// of the s×s output phases is a stride-1 "full" conv of `x` with a flipped sub-kernel; the phases are
/// computed as one conv with s²·C_out channels and interleaved into the output.
/// `gemm`: by `conv_gemm`'s kernels (config `gemm_convs`).
pub fn subpixel_deconv(deconv: &ConvTranspose2d, x: Tensor<4>, gemm: bool) -> Tensor<4> {
    let [ci, co, kh, kw] = deconv.weight.dims();
    let (w6, s, m) = kernel_phases(deconv.weight.val(), deconv.stride, "subpixel_deconv");
    let [n, _, h, wd] = x.dims();
    // Phase (py, px), tap (t, u) uses kernel element (t·s + py, u·s + px), flipped along t and u.
    let wp = w6
        .flip([2, 4])
        .permute([3, 5, 1, 0, 2, 4])
        .reshape([s * s * co, ci, m, m]);
    let y = conv2d(
        x,
        wp,
        None,
        ConvOptions::new([1, 1], [m - 1, m - 1], [1, 1], 1),
        gemm,
    );
    let (ph, pw) = (h + m - 1, wd + m - 1);
    let y6: Tensor<6> = y.reshape([n, s, s, co, ph, pw]);
    let y = y6
        .permute([0, 3, 4, 1, 5, 2])
        .reshape([n, co, ph * s, pw * s]);
    let [op, opw] = deconv.padding_out;
    let (oh, ow) = ((h - 1) * s + kh + op, (wd - 1) * s + kw + opw);
    let y = fit(y, [oh, ow]);
    match &deconv.bias {
        Some(b) => y + b.val().reshape([1, co, 1, 1]),
        None => y,
    }
}

/// A kernel [A, B, kh, kw] zero-padded to a multiple m·s of the (square) stride s on both sides and
/// cut into its s×s phases: [A, B, m, s, m, s], where element (t·s + p, u·s + q) is [.., t, p, u, q].
fn kernel_phases(w: Tensor<4>, stride: [usize; 2], op: &str) -> (Tensor<6>, usize, usize) {
    let [a, b, kh, kw] = w.dims();
    let [s, sw] = stride;
    assert_eq!(s, sw, "{op}: square strides only");
    let m = kh.max(kw).div_ceil(s);
    (fit(w, [m * s, m * s]).reshape([a, b, m, s, m, s]), s, m)
}

/// Crops or zero-pads (at the end) the two spatial dimensions to `[h, w]`; a dimension that already
/// fits is left alone (a full-length `narrow` would still cost a zero-filled full-size gradient in the
/// backward pass).
fn fit(x: Tensor<4>, [h, w]: [usize; 2]) -> Tensor<4> {
    fit_dim(fit_dim(x, 2, h), 3, w)
}

fn fit_dim(x: Tensor<4>, dim: usize, len: usize) -> Tensor<4> {
    let have = x.dims()[dim];
    if have == len {
        return x;
    }
    if have > len {
        return x.narrow(dim, 0, len);
    }
    let mut shape = x.dims();
    shape[dim] = len - have;
    let z = Tensor::zeros(shape, &x.device());
    Tensor::cat(vec![x, z], dim)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param;
    use burn::nn::conv::{Conv2dConfig, ConvTranspose2dConfig};
    use burn::tensor::{Distribution, Tensor};

    /// Relative gap of two gradients: max |a − b| / max |a|.
    fn rel<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
        let scale = a.clone().abs().max().into_scalar::<f32>().max(1e-6);
        (a - b).abs().max().into_scalar::<f32>() / scale
    }

    /// `ours` and `burns` (the same layer applied to `x` both ways) agree in shape, value, and the
    /// gradients of the weight, the bias and the input under a random output gradient.
    fn assert_same_layer(
        ours: Tensor<4>,
        burns: Tensor<4>,
        x: &Tensor<4>,
        weight: &Param<Tensor<4>>,
        bias: &Param<Tensor<1>>,
        case: &str,
    ) {
        assert_eq!(ours.dims(), burns.dims(), "{case}");
        let out_gap = (ours.clone() - burns.clone())
            .abs()
            .max()
            .into_scalar::<f32>();
        assert!(out_gap < 1e-5, "output {case}");
        let g: Tensor<4> =
            Tensor::random(burns.dims(), Distribution::Normal(0.0, 1.0), &x.device());
        let go = (ours * g.clone()).sum().backward();
        let gb = (burns * g).sum().backward();
        let w = |gr| weight.grad(gr).unwrap();
        assert!(rel(w(&gb), w(&go)) < 1e-5, "weight grad {case}");
        let b = |gr| bias.grad(gr).unwrap();
        assert!(rel(b(&gb), b(&go)) < 1e-5, "bias grad {case}");
        let xg = |gr| x.grad(gr).unwrap();
        assert!(rel(xg(&gb), xg(&go)) < 1e-5, "input grad {case}");
    }

    /// Every (kernel, stride, side) the presets use for the encoder's first layer (quick 4/2 on 32,
    /// paper 4/3 on 96, smoke), plus odd sides and a kernel that is not a multiple of the stride.
    #[test]
    fn space_to_depth_conv_equals_burns_conv_with_its_gradients() {
        let d = crate::default_device();
        for (k, s, side, co) in [(4, 2, 32, 8), (4, 3, 96, 4), (4, 2, 15, 6), (5, 2, 17, 3)] {
            let conv = Conv2dConfig::new([3, co], [k, k])
                .with_stride([s, s])
                .init(&d);
            let x: Tensor<4> =
                Tensor::random([2, 3, side, side], Distribution::Normal(0.0, 1.0), &d)
                    .require_grad();
            let ours = space_to_depth_conv(&conv, x.clone(), false);
            let burns = conv.forward(x.clone());
            let bias = conv.bias.as_ref().unwrap();
            assert_same_layer(
                ours,
                burns,
                &x,
                &conv.weight,
                bias,
                &format!("k {k} s {s} side {side}"),
            );
        }
    }

    /// The decoder's last layer in every preset (quick 6/2 from 14, paper 6/3 from 31, smoke), plus a
    /// kernel that is not a multiple of the stride and an output padding.
    #[test]
    fn subpixel_deconv_equals_burns_transposed_conv_with_its_gradients() {
        let d = crate::default_device();
        for (k, s, op, side, ci) in [
            (6, 2, 0, 14, 8),
            (6, 3, 0, 31, 4),
            (5, 2, 0, 6, 5),
            (6, 2, 1, 5, 3),
        ] {
            let dc = ConvTranspose2dConfig::new([ci, 3], [k, k])
                .with_stride([s, s])
                .with_padding_out([op, op])
                .init(&d);
            let x: Tensor<4> =
                Tensor::random([2, ci, side, side], Distribution::Normal(0.0, 1.0), &d)
                    .require_grad();
            let ours = subpixel_deconv(&dc, x.clone(), false);
            let burns = dc.forward(x.clone());
            let bias = dc.bias.as_ref().unwrap();
            assert_same_layer(
                ours,
                burns,
                &x,
                &dc.weight,
                bias,
                &format!("k {k} s {s} op {op}"),
            );
        }
    }
}
