//! Conv and transposed-conv layers whose kernel gradient is one im2col + GEMM per chunk of images
//! (config `gemm_convs`; off in the presets while the committed `quick` reference is the
//! other one).
//!
//! *Why:* burn 0.22 computes a conv's kernel gradient, and a transposed conv's, as another conv with
//! batch and channels swapped and the stride as dilation (`burn-backend` `conv2d_weight_grad_no_groups`).
//! On burn-flex that conv has the whole batch of images as its channel axis and the output side as
//! its kernel: an im2col of `N·Ho·Wo` columns per input channel and a GEMM with `kh·kw` (16) output
//! columns, after an NHWC copy of both operands. In a `quick` `dlc` step the two kernel gradients
//! were 18 % of the time (perf, 1 thread) while the forward convs, same multiply-adds, were 15 %.
//! Here the same sum is the textbook form: for a chunk of images, `im2col(a)` as `[C·kh·kw, n·Ho·Wo]`
//! and the output gradient as `[C_out, n·Ho·Wo]`, one GEMM `[C_out, C·kh·kw]` accumulated over the
//! chunks.
//!
//! Forward, input gradient and bias gradient are burn-flex's own calls, bit for bit; only the
//! kernel gradient is summed in another order (so the field: training curves differ at rounding,
//! ARCHITECTURE.md's invariant). The chunks and the parts they are summed in depend on the shapes
//! only, never on the thread count, so the result is the same on 1 thread or 16.

use crate::fused::{AdFlex, contiguous, flex, is_ad_flex, primitive, values};
use burn::backend::Flex;
use burn::backend::autodiff::{
    checkpoint::{base::Checkpointer, strategy::NoCheckpointing},
    grads::Gradients,
    ops::{Backward, Ops, OpsKind},
};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::ModuleOps;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::{Conv2d, ConvTranspose2d};
use burn::tensor::Tensor;
use burn::tensor::module::{conv_transpose2d as burn_conv_transpose2d, conv2d as burn_conv2d};
use burn::tensor::ops::{ConvOptions, ConvTransposeOptions};
use rayon::prelude::*;

/// Columns of one chunk's GEMM (images × output positions), about: enough work per GEMM call to
/// run at speed, a column buffer of a few MB even for `paper`'s widest layer (C·kh·kw = 2048).
const CHUNK_COLUMNS: usize = 2048;
/// At most this many partial sums, each over a contiguous run of chunks, summed in order at the end:
/// the parallelism, fixed so the result does not depend on the thread count.
const MAX_PARTS: usize = 32;

/// Where a kernel tap reads the sampled tensor: output position `o` and tap `t` read row
/// `o·stride + t·dilation − pad` (zero outside), per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Taps {
    pub kernel: [usize; 2],
    pub stride: [usize; 2],
    pub pad: [usize; 2],
    pub dilation: [usize; 2],
}

/// `out[q, c, i, j] = Σ_n Σ_(y, x) b[n, q, y, x] · a[n, c, y·s + i·d − p, x·s + j·d − p]`, the kernel
/// gradient of both layer kinds: for a conv, `a` is its input and `b` its output gradient (`out` is
/// `[C_out, C_in, kh, kw]`); for a transposed conv, `a` is its output gradient and `b` its input
/// (`out` is `[C_in, C_out, kh, kw]`, burn's layout for that kernel). Shapes are `[N, C, H, W]` and
/// `[N, Q, Ho, Wo]`; `a` and `b` are row-major.
pub fn kernel_grad(
    a: &[f32],
    a_shape: [usize; 4],
    b: &[f32],
    b_shape: [usize; 4],
    t: Taps,
) -> Vec<f32> {
    let [n, c, h, w] = a_shape;
    let [nb, q, ho, wo] = b_shape;
    assert_eq!(n, nb, "kernel_grad: batch sizes differ");
    assert_eq!(a.len(), n * c * h * w, "kernel_grad: a is not {a_shape:?}");
    assert_eq!(
        b.len(),
        n * q * ho * wo,
        "kernel_grad: b is not {b_shape:?}"
    );
    let [kh, kw] = t.kernel;
    let rows = c * kh * kw;
    let out_len = q * rows;
    let plane = ho * wo;
    if n == 0 || plane == 0 || out_len == 0 {
        return vec![0.0; out_len];
    }
    let per_chunk = (CHUNK_COLUMNS / plane).clamp(1, n);
    let chunks = n.div_ceil(per_chunk);
    let parts = chunks.min(MAX_PARTS);
    let geo = Geometry {
        a_shape,
        b_shape,
        t,
    };
    let partials: Vec<Vec<f32>> = (0..parts)
        .into_par_iter()
        .map(|p| {
            let (c0, c1) = (p * chunks / parts, (p + 1) * chunks / parts);
            let mut acc = vec![0f32; out_len];
            let mut cols = vec![0f32; rows * per_chunk * plane];
            let mut bm = vec![0f32; q * per_chunk * plane];
            for ch in c0..c1 {
                let n0 = ch * per_chunk;
                let imgs = per_chunk.min(n - n0);
                let k = imgs * plane;
                geo.im2col(a, n0, imgs, &mut cols[..rows * k]);
                geo.gather_b(b, n0, imgs, &mut bm[..q * k]);
                // acc[q, r] (+)= Σ_k bm[q, k] · cols[r, k]
                gemm_abt(
                    &mut acc,
                    &bm[..q * k],
                    &cols[..rows * k],
                    q,
                    rows,
                    k,
                    ch > c0,
                );
            }
            acc
        })
        .collect();
    let mut out = partials[0].clone();
    for part in &partials[1..] {
        for (o, v) in out.iter_mut().zip(part) {
            *o += v;
        }
    }
    out
}

struct Geometry {
    a_shape: [usize; 4],
    b_shape: [usize; 4],
    t: Taps,
}

impl Geometry {
    /// `cols[r, l·Ho·Wo + y·Wo + x]` for row `r = (c, i, j)` and image `n0 + l`: the value tap (i, j)
    /// reads at output position (y, x), or 0 in the padding.
    fn im2col(&self, a: &[f32], n0: usize, imgs: usize, cols: &mut [f32]) {
        let [_, c, h, w] = self.a_shape;
        let [_, _, ho, wo] = self.b_shape;
        let Taps {
            kernel: [kh, kw],
            stride: [sh, sw],
            pad: [ph, pw],
            dilation: [dh, dw],
        } = self.t;
        let k = imgs * ho * wo;
        for ci in 0..c {
            for i in 0..kh {
                for j in 0..kw {
                    let r = (ci * kh + i) * kw + j;
                    let row = &mut cols[r * k..(r + 1) * k];
                    // Output columns x whose input column x·sw + j·dw − pw lies in [0, w).
                    let off = (j * dw) as isize - pw as isize;
                    let x_lo = first_inside(off, sw).min(wo);
                    let x_hi = last_inside(off, sw, w).min(wo).max(x_lo);
                    for l in 0..imgs {
                        let src = &a[((n0 + l) * c + ci) * h * w..][..h * w];
                        for y in 0..ho {
                            let dst = &mut row[(l * ho + y) * wo..][..wo];
                            let iy = (y * sh + i * dh) as isize - ph as isize;
                            if iy < 0 || iy >= h as isize {
                                dst.fill(0.0);
                                continue;
                            }
                            let line = &src[iy as usize * w..][..w];
                            dst[..x_lo].fill(0.0);
                            dst[x_hi..].fill(0.0);
                            let ix0 = (x_lo * sw) as isize + off;
                            if sw == 1 {
                                let ix0 = ix0 as usize;
                                dst[x_lo..x_hi].copy_from_slice(&line[ix0..ix0 + (x_hi - x_lo)]);
                            } else {
                                for (d, x) in dst[x_lo..x_hi].iter_mut().zip(0..) {
                                    *d = line[(ix0 + (x * sw) as isize) as usize];
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// `bm[q, l·Ho·Wo + p] = b[n0 + l, q, p]`: the chunk's output gradient as one matrix.
    fn gather_b(&self, b: &[f32], n0: usize, imgs: usize, bm: &mut [f32]) {
        let [_, q, ho, wo] = self.b_shape;
        let plane = ho * wo;
        let k = imgs * plane;
        for qi in 0..q {
            for l in 0..imgs {
                let src = &b[((n0 + l) * q + qi) * plane..][..plane];
                bm[qi * k + l * plane..][..plane].copy_from_slice(src);
            }
        }
    }
}

/// The first x ≥ 0 with x·s + off ≥ 0.
fn first_inside(off: isize, s: usize) -> usize {
    if off >= 0 {
        0
    } else {
        (-off as usize).div_ceil(s)
    }
}

/// One past the last x with x·s + off < len (0 when there is none).
fn last_inside(off: isize, s: usize, len: usize) -> usize {
    let room = len as isize - off;
    if room <= 0 {
        0
    } else {
        (room as usize).div_ceil(s)
    }
}

/// `dst[m, n] = (accumulate ? dst[m, n] : 0) + Σ_k lhs[m, k] · rhs[n, k]`, all row-major, on one
/// thread (the parts are the parallelism).
fn gemm_abt(
    dst: &mut [f32],
    lhs: &[f32],
    rhs: &[f32],
    m: usize,
    n: usize,
    k: usize,
    accumulate: bool,
) {
    assert!(dst.len() >= m * n && lhs.len() >= m * k && rhs.len() >= n * k);
    // SAFETY: the assert above bounds every index gemm reads or writes: dst [m, n] with strides
    // (n, 1), lhs [m, k] with (k, 1), rhs read as the k×n matrix rhs[n, k]ᵀ with strides (1, k).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            lhs.as_ptr(),
            1,
            k as isize,
            rhs.as_ptr(),
            k as isize,
            1,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The layers as autodiff ops
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
enum Kind {
    Conv(ConvOptions<2>),
    Transposed(ConvTransposeOptions<2>),
}

/// One conv node; `P` is 3 with a bias, 2 without (parents x, weight[, bias], as burn's own).
#[derive(Debug)]
struct ConvNode<const P: usize>;

#[derive(Clone, Debug)]
struct ConvState {
    kind: Kind,
    x: FlexTensor,
    weight: FlexTensor,
    bias: Option<FlexTensor>,
}

impl<const P: usize> Backward<Flex, P> for ConvNode<P> {
    type State = ConvState;

    fn backward(self, ops: Ops<ConvState, P>, grads: &mut Gradients, _: &mut Checkpointer) {
        let g = grads.consume::<Flex>(&ops.node);
        let ConvState {
            kind,
            x,
            weight,
            bias,
        } = ops.state;
        let parents = ops.parents;
        if let Some(p) = &parents[0] {
            let dx = match &kind {
                Kind::Conv(o) => {
                    Flex::conv2d_x_backward(x.clone(), weight.clone(), g.clone(), o.clone())
                }
                Kind::Transposed(o) => {
                    Flex::conv_transpose2d_x_backward(weight.clone(), g.clone(), o.clone())
                }
            };
            grads.register::<Flex>(p.id, dx);
        }
        if let Some(p) = &parents[1] {
            let kernel: [usize; 2] = {
                let s = weight.layout().shape();
                [s[2], s[3]]
            };
            let (gc, xc) = (contiguous(&g), contiguous(&x));
            let shape = |t: &FlexTensor| -> [usize; 4] {
                let s = t.layout().shape();
                [s[0], s[1], s[2], s[3]]
            };
            let dw = match &kind {
                Kind::Conv(o) => {
                    let taps = Taps {
                        kernel,
                        stride: o.stride,
                        pad: o.padding.map(|p| p.0),
                        dilation: o.dilation,
                    };
                    kernel_grad(values(&xc), shape(&xc), values(&gc), shape(&gc), taps)
                }
                Kind::Transposed(o) => {
                    let taps = Taps {
                        kernel,
                        stride: o.stride,
                        pad: o.padding,
                        dilation: o.dilation,
                    };
                    kernel_grad(values(&gc), shape(&gc), values(&xc), shape(&xc), taps)
                }
            };
            grads.register::<Flex>(p.id, flex(dw, weight.layout().shape().clone()));
        }
        if P == 3
            && let (Some(p), Some(b)) = (&parents[2], bias)
        {
            let db = match &kind {
                Kind::Conv(_) => Flex::conv2d_bias_backward(x, b, g),
                Kind::Transposed(_) => Flex::conv_transpose2d_bias_backward(x, b, g),
            };
            grads.register::<Flex>(p.id, db);
        }
    }
}

/// Whether the op can take the GEMM path: autodiff burn-flex f32, one group, symmetric padding.
fn gemm_path(
    x: &Tensor<4>,
    w: &Tensor<4>,
    b: &Option<Tensor<1>>,
    groups: usize,
    symmetric: bool,
) -> bool {
    groups == 1 && symmetric && is_ad_flex(x) && is_ad_flex(w) && b.as_ref().is_none_or(is_ad_flex)
}

/// Runs `kind` as a graph node of this module's backward.
fn node(kind: Kind, x: Tensor<4>, w: Tensor<4>, b: Option<Tensor<1>>) -> Tensor<4> {
    let (x, nx) = primitive(x).into_parts();
    let (w, nw) = primitive(w).into_parts();
    let forward = |x: FlexTensor, w: FlexTensor, b: Option<FlexTensor>| match &kind {
        Kind::Conv(o) => Flex::conv2d(x, w, b, o.clone()),
        Kind::Transposed(o) => Flex::conv_transpose2d(x, w, b, o.clone()),
    };
    let out = match b {
        Some(b) => {
            let (b, nb) = primitive(b).into_parts();
            match ConvNode::<3>
                .prepare::<NoCheckpointing>([nx, nw, nb])
                .compute_bound()
                .stateful()
            {
                OpsKind::Tracked(prep) => {
                    let y = forward(x.clone(), w.clone(), Some(b.clone()));
                    prep.finish(
                        ConvState {
                            kind: kind.clone(),
                            x,
                            weight: w,
                            bias: Some(b),
                        },
                        y,
                    )
                }
                OpsKind::UnTracked(prep) => prep.finish(forward(x, w, Some(b))),
            }
        }
        None => match ConvNode::<2>
            .prepare::<NoCheckpointing>([nx, nw])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let y = forward(x.clone(), w.clone(), None);
                prep.finish(
                    ConvState {
                        kind: kind.clone(),
                        x,
                        weight: w,
                        bias: None,
                    },
                    y,
                )
            }
            OpsKind::UnTracked(prep) => prep.finish(forward(x, w, None)),
        },
    };
    Tensor::from_primitive::<AdFlex>(out)
}

/// burn's `conv2d`, with the kernel gradient of this module when `gemm` is set (and the device is
/// autodiff burn-flex; anywhere else burn's op runs).
pub fn conv2d(
    x: Tensor<4>,
    w: Tensor<4>,
    b: Option<Tensor<1>>,
    o: ConvOptions<2>,
    gemm: bool,
) -> Tensor<4> {
    let symmetric = o.padding.iter().all(|p| p.0 == p.1);
    if gemm && gemm_path(&x, &w, &b, o.groups, symmetric) {
        node(Kind::Conv(o), x, w, b)
    } else {
        burn_conv2d(x, w, b, o)
    }
}

/// burn's `conv_transpose2d`, with the kernel gradient of this module when `gemm` is set.
pub fn conv_transpose2d(
    x: Tensor<4>,
    w: Tensor<4>,
    b: Option<Tensor<1>>,
    o: ConvTransposeOptions<2>,
    gemm: bool,
) -> Tensor<4> {
    if gemm && gemm_path(&x, &w, &b, o.groups, true) {
        node(Kind::Transposed(o), x, w, b)
    } else {
        burn_conv_transpose2d(x, w, b, o)
    }
}

/// `conv.forward(x)`, with this module's kernel gradient when `gemm` is set (valid padding only, the
/// networks' layers; any other padding runs burn's layer).
pub fn conv_layer(conv: &Conv2d, x: Tensor<4>, gemm: bool) -> Tensor<4> {
    if !gemm || !matches!(conv.padding, PaddingConfig2d::Valid) {
        return conv.forward(x);
    }
    let o = ConvOptions::new(conv.stride, [0, 0], conv.dilation, conv.groups);
    conv2d(
        x,
        conv.weight.val(),
        conv.bias.as_ref().map(|b| b.val()),
        o,
        true,
    )
}

/// `deconv.forward(x)`, with this module's kernel gradient when `gemm` is set.
pub fn deconv_layer(deconv: &ConvTranspose2d, x: Tensor<4>, gemm: bool) -> Tensor<4> {
    if !gemm {
        return deconv.forward(x);
    }
    let o = ConvTransposeOptions::new(
        deconv.stride,
        deconv.padding,
        deconv.padding_out,
        deconv.dilation,
        deconv.groups,
    );
    let b = deconv.bias.as_ref().map(|b| b.val());
    conv_transpose2d(x, deconv.weight.val(), b, o, true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn numbers(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
            })
            .collect()
    }

    fn tensor<const D: usize>(shape: [usize; D], seed: u64, d: &Device) -> Tensor<D> {
        let n = shape.iter().product();
        Tensor::from_data(TensorData::new(numbers(n, seed), shape), d)
    }

    /// The largest |a − b| over the largest |b|.
    fn rel_diff(a: &[f32], b: &[f32]) -> f32 {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(0f32, |m, v| m.max(v.abs())).max(1e-30);
        a.iter().zip(b).fold(0f32, |m, (x, y)| m.max((x - y).abs())) / scale
    }

    fn vals<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        crate::nets::to_vec(t)
    }

    /// Every gradient of `conv(x, w, b)` against a fixed output weighting: (y, dx, dw, db).
    fn grads(
        f: &dyn Fn(Tensor<4>, Tensor<4>, Option<Tensor<1>>) -> Tensor<4>,
        x: &Tensor<4>,
        w: &Tensor<4>,
        b: Option<&Tensor<1>>,
    ) -> [Vec<f32>; 4] {
        let (x, w) = (x.clone().require_grad(), w.clone().require_grad());
        let b = b.map(|b| b.clone().require_grad());
        let y = f(x.clone(), w.clone(), b.clone());
        let weights = tensor(y.dims(), 99, &y.device());
        let g = (y.clone() * weights).sum().backward();
        [
            vals(y),
            vals(x.grad(&g).unwrap()),
            vals(w.grad(&g).unwrap()),
            b.map(|b| vals(b.grad(&g).unwrap())).unwrap_or_default(),
        ]
    }

    /// Forward, input and bias gradients are burn's own bit for bit; the kernel gradient is the same
    /// sum to float rounding.
    fn check(ours: [Vec<f32>; 4], burns: [Vec<f32>; 4], what: &str) {
        assert_eq!(ours[0], burns[0], "{what}: forward");
        assert_eq!(ours[1], burns[1], "{what}: input gradient");
        assert_eq!(ours[3], burns[3], "{what}: bias gradient");
        let e = rel_diff(&ours[2], &burns[2]);
        assert!(
            e < 1e-5,
            "{what}: kernel gradient differs by {e} of its scale"
        );
    }

    #[test]
    fn conv_gradients_are_burns_for_every_geometry_the_networks_use_and_more() {
        let d = Device::flex().autodiff();
        // (N, C_in, side, C_out, k, stride, pad, dilation, bias)
        for (n, ci, side, co, k, s, p, dil, bias) in [
            (5, 12, 16, 8, 2, 1, 0, 1, true), // quick encoder layer 1 (space-to-depth)
            (5, 8, 15, 16, 4, 2, 0, 1, true), // quick encoder layer 2
            (3, 32, 2, 64, 2, 1, 0, 1, true), // quick encoder layer 4
            (4, 8, 14, 12, 3, 1, 2, 1, false), // quick decoder layer 4 (sub-pixel)
            (2, 27, 33, 32, 2, 1, 0, 1, true), // paper encoder layer 1 (space-to-depth, s 3)
            (3, 3, 11, 5, 3, 3, 1, 2, true),  // stride 3, padding, dilation
            (2, 4, 9, 3, 5, 2, 2, 1, false),  // padding wider than a stride
        ] {
            let x = tensor([n, ci, side, side], 1, &d);
            let w = tensor([co, ci, k, k], 2, &d);
            let b = bias.then(|| tensor([co], 3, &d));
            let o = ConvOptions::new([s, s], [p, p], [dil, dil], 1);
            let ours = grads(
                &|x, w, b| conv2d(x, w, b, o.clone(), true),
                &x,
                &w,
                b.as_ref(),
            );
            let burns = grads(
                &|x, w, b| conv2d(x, w, b, o.clone(), false),
                &x,
                &w,
                b.as_ref(),
            );
            check(
                ours,
                burns,
                &format!("conv {n} {ci} {side} {co} k{k} s{s} p{p} d{dil}"),
            );
        }
    }

    #[test]
    fn transposed_conv_gradients_are_burns() {
        let d = Device::flex().autodiff();
        // (N, C_in, side, C_out, k, stride, pad, out_pad)
        for (n, ci, side, co, k, s, p, op) in [
            (4, 256, 1, 32, 2, 1, 0, 0), // quick decoder layer 1
            (4, 32, 2, 16, 4, 2, 0, 0),  // quick decoder layer 2
            (4, 16, 6, 8, 4, 2, 0, 0),   // quick decoder layer 3
            (2, 64, 13, 32, 6, 2, 0, 1), // paper decoder layer 3 (output padding)
            (3, 5, 7, 4, 3, 3, 1, 2),    // stride 3, padding
        ] {
            let x = tensor([n, ci, side, side], 4, &d);
            let w = tensor([ci, co, k, k], 5, &d);
            let b = tensor([co], 6, &d);
            let o = ConvTransposeOptions::new([s, s], [p, p], [op, op], [1, 1], 1);
            let ours = grads(
                &|x, w, b| conv_transpose2d(x, w, b, o.clone(), true),
                &x,
                &w,
                Some(&b),
            );
            let burns = grads(
                &|x, w, b| conv_transpose2d(x, w, b, o.clone(), false),
                &x,
                &w,
                Some(&b),
            );
            check(
                ours,
                burns,
                &format!("conv_transpose {n} {ci} {side} {co} k{k} s{s} p{p} op{op}"),
            );
        }
    }

    #[test]
    fn the_kernel_gradient_does_not_depend_on_the_thread_count() {
        // 200 images of 12×12 output: 15 chunks in 15 parts, so threads do split the work.
        let (n, c, side, q) = (200, 3, 13, 4);
        let a = numbers(n * c * side * side, 7);
        let b = numbers(n * q * 12 * 12, 8);
        let taps = Taps {
            kernel: [2, 2],
            stride: [1, 1],
            pad: [0, 0],
            dilation: [1, 1],
        };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| kernel_grad(&a, [n, c, side, side], &b, [n, q, 12, 12], taps))
        };
        let one = run(1);
        assert_eq!(run(3), one);
        assert_eq!(run(8), one);
    }

    #[test]
    fn untracked_and_inner_device_convs_run_burns_op() {
        let d = Device::flex().autodiff();
        let x = tensor([2, 3, 8, 8], 1, &d);
        let w = tensor([4, 3, 3, 3], 2, &d);
        let o = ConvOptions::new([2, 2], [1, 1], [1, 1], 1);
        let ours = vals(conv2d(x.clone(), w.clone(), None, o.clone(), true));
        assert_eq!(
            ours,
            vals(burn_conv2d(x.clone(), w.clone(), None, o.clone()))
        );
        let inner = Device::flex();
        let (x, w) = (x.to_device(&inner), w.to_device(&inner));
        assert_eq!(
            vals(conv2d(x.clone(), w.clone(), None, o.clone(), true)),
            vals(burn_conv2d(x, w, None, o))
        );
    }
}
