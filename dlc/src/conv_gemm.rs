//! Conv and transposed-conv layers as im2col / col2im + one GEMM per chunk of images (config
//! `gemm_convs`, on in every preset).
//!
//! *Why:* burn-flex 0.22 runs a conv, and a transposed conv, one image at a time: per image a GEMM
//! whose column count is that image's output positions (1, 4 or 36 on the inner layers of `quick`).
//! And burn computes both kernel gradients as another conv with batch and channels swapped and the
//! stride as dilation (`burn-backend` `conv2d_weight_grad_no_groups`): an im2col of `N·Ho·Wo` columns
//! per input channel and a GEMM with `kh·kw` (16) output columns. In a `quick` `dlc` step the convs
//! were about half the time (perf, 1 thread). Here every image-side product is the textbook form
//! over a chunk of images at once:
//! * a conv's forward and a transposed conv's input gradient: `im2col(a)` as `[C·kh·kw, n·Ho·Wo]`, one
//!   GEMM with the kernel ([`conv_forward`]);
//! * a transposed conv's forward and a conv's input gradient: one GEMM of the kernel with the chunk's
//!   input as `[C, n·H·W]` into columns, then a col2im ([`conv_transpose_forward`]);
//! * both kernel gradients: `im2col(a)` and the output gradient as `[Q, n·Ho·Wo]`, one GEMM
//!   accumulated over the chunks ([`kernel_grad`]).
//!
//! The bias gradient stays burn's (its default, a sum per channel). The rest are burn's sums in
//! another order: the same to float rounding (tested on every layer geometry the networks use),
//! which is why this is a config field (training curves differ from `false` from the rounding on;
//! ARCHITECTURE.md's invariant).
//! Chunks, and the parts a kernel gradient is summed in, depend on the shapes only, never on the
//! thread count, so the result is the same on 1 thread or 16. Acting (the inner device) runs the
//! same kernels, so a policy acts on what it was trained on, to rounding (bit for bit where the
//! batch is the same: gemm picks its kernel by shape).

use crate::fused::{AdFlex, contiguous, flex, is_ad_flex, is_flex, primitive, values};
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
use burn::tensor::module::{conv_transpose2d as burn_conv_transpose2d, conv2d as burn_conv2d};
use burn::tensor::ops::{ConvOptions, ConvTransposeOptions};
use burn::tensor::{Shape, Tensor};
use rayon::prelude::*;

/// Columns of one chunk's GEMM (images × output positions), about (one image where its plane alone
/// is wider): enough work per GEMM call to run at speed, and a column buffer of at most 16 MiB at
/// `paper`'s widest layer (C·kh·kw = 2048 rows), one per chunk in flight.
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
        out: [ho, wo],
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
                gather(b, b_shape, n0, imgs, &mut bm[..q * k]);
                // acc[q, r] (+)= Σ_k bm[q, k] · cols[r, k]
                let (lhs, rhs) = (
                    View::rows(&bm[..q * k], k),
                    View::transposed(&cols[..rows * k], k),
                );
                gemm(&mut acc, q, rows, k, lhs, rhs, ch > c0);
            }
            acc
        })
        .collect();
    // Summed in part order: part 0, then + part 1, + part 2, ...
    partials
        .into_iter()
        .reduce(|mut out, part| {
            out.iter_mut().zip(&part).for_each(|(o, v)| *o += v);
            out
        })
        .expect("at least one part")
}

/// Images per chunk of a forward kernel: about `CHUNK_COLUMNS` columns, and at most ⌈n / `MIN_CHUNKS`⌉
/// images (so about `MIN_CHUNKS` chunks for the threads to share). Shapes only, never the thread
/// count: the result does not depend on it. (gemm picks its kernel by shape, so an image's bits
/// do depend on how many images share its chunk: the same batch gives the same bits.)
fn images_per_chunk(n: usize, plane: usize) -> usize {
    (CHUNK_COLUMNS / plane.max(1)).clamp(1, n.div_ceil(MIN_CHUNKS).max(1))
}

/// Runs `f(first image, images, their outputs)` on each chunk of `per_chunk` images of `y`
/// (`per_image` values each), the chunks in parallel: each writes only its own images.
fn for_each_chunk(
    y: &mut [f32],
    per_chunk: usize,
    per_image: usize,
    f: impl Fn(usize, usize, &mut [f32]) + Send + Sync,
) {
    y.par_chunks_mut(per_chunk * per_image)
        .enumerate()
        .for_each(|(ch, ys)| f(ch * per_chunk, ys.len() / per_image, ys));
}

/// About this many chunks for a forward kernel where the batch has the images.
const MIN_CHUNKS: usize = 8;

/// The conv `out[n, q, v, u] = b[q] + Σ_(c, i, j) w[q, c, i, j] · a[n, c, v·s + i·d − p, u·s + j·d − p]`
/// for `a` `[N, C, H, W]`, `w` `[Q, C, kh, kw]` and output side `out` (the conv's), all row-major:
/// per chunk of images one im2col and one GEMM. A conv's forward, and a transposed conv's input
/// gradient (with `a` its output gradient and `w` its kernel read as `[C_in, C_out, kh, kw]`).
pub fn conv_forward(
    a: &[f32],
    a_shape: [usize; 4],
    w: &[f32],
    q: usize,
    bias: Option<&[f32]>,
    out: [usize; 2],
    t: Taps,
) -> Vec<f32> {
    let [n, c, h, wd] = a_shape;
    let [kh, kw] = t.kernel;
    let rows = c * kh * kw;
    assert_eq!(
        a.len(),
        n * c * h * wd,
        "conv_forward: a is not {a_shape:?}"
    );
    assert_eq!(
        w.len(),
        q * rows,
        "conv_forward: w is not [{q}, {c}, {kh}, {kw}]"
    );
    let plane = out[0] * out[1];
    let mut y = vec![0f32; n * q * plane];
    if y.is_empty() {
        return y;
    }
    let per_chunk = images_per_chunk(n, plane);
    let geo = Geometry { a_shape, out, t };
    for_each_chunk(&mut y, per_chunk, q * plane, |n0, imgs, ys| {
        let k = imgs * plane;
        let mut cols = vec![0f32; rows * k];
        let mut dst = vec![0f32; q * k];
        geo.im2col(a, n0, imgs, &mut cols);
        gemm(
            &mut dst,
            q,
            k,
            rows,
            View::rows(w, rows),
            View::rows(&cols, k),
            false,
        );
        for l in 0..imgs {
            for qi in 0..q {
                let src = &dst[qi * k + l * plane..][..plane];
                let out = &mut ys[(l * q + qi) * plane..][..plane];
                match bias {
                    Some(b) => out.iter_mut().zip(src).for_each(|(o, v)| *o = v + b[qi]),
                    None => out.copy_from_slice(src),
                }
            }
        }
    });
    y
}

/// The transposed conv `y[n, q, y·s + i·d − p, x·s + j·d − p] += x[n, c, y, x] · w[c, q, i, j]` (plus
/// `b[q]` everywhere, taps outside the output dropped) for `x` `[N, C, H, W]`, `w` `[C, Q, kh, kw]`
/// and output side `out`, all row-major: per chunk of images one GEMM into columns and a col2im
/// (taps added in (i, j) order). A transposed conv's forward, and a conv's input gradient (with `x`
/// its output gradient and `w` its kernel, read as `[C_out, C_in, kh, kw]`).
pub fn conv_transpose_forward(
    x: &[f32],
    x_shape: [usize; 4],
    w: &[f32],
    q: usize,
    bias: Option<&[f32]>,
    out: [usize; 2],
    t: Taps,
) -> Vec<f32> {
    let [n, c, h, wd] = x_shape;
    let [kh, kw] = t.kernel;
    let rows = q * kh * kw;
    assert_eq!(
        x.len(),
        n * c * h * wd,
        "conv_transpose_forward: x is not {x_shape:?}"
    );
    assert_eq!(
        w.len(),
        c * rows,
        "conv_transpose_forward: w is not [{c}, {q}, {kh}, {kw}]"
    );
    let [oh, ow] = out;
    let (plane, out_plane) = (h * wd, oh * ow);
    let mut y = vec![0f32; n * q * out_plane];
    if y.is_empty() {
        return y;
    }
    let per_chunk = images_per_chunk(n, plane);
    let Taps {
        stride: [sh, sw],
        pad: [ph, pw],
        dilation: [dh, dw],
        ..
    } = t;
    for_each_chunk(&mut y, per_chunk, q * out_plane, |n0, imgs, ys| {
        let k = imgs * plane;
        let mut xm = vec![0f32; c * k];
        let mut cols = vec![0f32; rows * k];
        gather(x, x_shape, n0, imgs, &mut xm);
        // cols[(q, i, j), (l, y, x)] = Σ_c w[c, (q, i, j)] · xm[c, (l, y, x)]
        gemm(
            &mut cols,
            rows,
            k,
            c,
            View::transposed(w, rows),
            View::rows(&xm, k),
            false,
        );
        for l in 0..imgs {
            for qi in 0..q {
                let dst = &mut ys[(l * q + qi) * out_plane..][..out_plane];
                dst.fill(bias.map_or(0.0, |b| b[qi]));
                for i in 0..kh {
                    for j in 0..kw {
                        let src = &cols[((qi * kh + i) * kw + j) * k + l * plane..][..plane];
                        let off = (j * dw) as isize - pw as isize;
                        let x_lo = first_inside(off, sw).min(wd);
                        let x_hi = last_inside(off, sw, ow).min(wd).max(x_lo);
                        for yy in 0..h {
                            let oy = (yy * sh + i * dh) as isize - ph as isize;
                            if oy < 0 || oy >= oh as isize {
                                continue;
                            }
                            let line = &mut dst[oy as usize * ow..][..ow];
                            let row = &src[yy * wd..][..wd];
                            for xx in x_lo..x_hi {
                                line[(xx as isize * sw as isize + off) as usize] += row[xx];
                            }
                        }
                    }
                }
            }
        }
    });
    y
}

/// What an im2col reads: the sampled tensor's shape, the output side, the taps.
struct Geometry {
    a_shape: [usize; 4],
    out: [usize; 2],
    t: Taps,
}

impl Geometry {
    /// `cols[r, l·Ho·Wo + y·Wo + x]` for row `r = (c, i, j)` and image `n0 + l`: the value tap (i, j)
    /// reads at output position (y, x), or 0 in the padding.
    fn im2col(&self, a: &[f32], n0: usize, imgs: usize, cols: &mut [f32]) {
        let [_, c, h, w] = self.a_shape;
        let [ho, wo] = self.out;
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
                        for oy in 0..ho {
                            let dst = &mut row[(l * ho + oy) * wo..][..wo];
                            let iy = (oy * sh + i * dh) as isize - ph as isize;
                            if iy < 0 || iy >= h as isize {
                                dst.fill(0.0);
                                continue;
                            }
                            dst[..x_lo].fill(0.0);
                            dst[x_hi..].fill(0.0);
                            if x_lo == x_hi {
                                // No column of this tap lies inside the input (wide padding).
                                continue;
                            }
                            let line = &src[iy as usize * w..][..w];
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
}

/// `bm[q, l·H·W + p] = b[n0 + l, q, p]` for `b` of `shape` `[N, Q, H, W]`: a chunk of images as one
/// `[Q, imgs·H·W]` matrix.
fn gather(b: &[f32], shape: [usize; 4], n0: usize, imgs: usize, bm: &mut [f32]) {
    let [_, q, h, w] = shape;
    let plane = h * w;
    let k = imgs * plane;
    for qi in 0..q {
        for l in 0..imgs {
            let src = &b[((n0 + l) * q + qi) * plane..][..plane];
            bm[qi * k + l * plane..][..plane].copy_from_slice(src);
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

/// A matrix in a slice: element (r, c) at `r·rs + c·cs`.
#[derive(Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rs: usize,
    cs: usize,
}

impl<'a> View<'a> {
    /// `rows × cols`, row-major.
    fn rows(data: &'a [f32], cols: usize) -> Self {
        Self {
            data,
            rs: cols,
            cs: 1,
        }
    }

    /// The transpose of a row-major matrix with `cols` columns.
    fn transposed(data: &'a [f32], cols: usize) -> Self {
        Self {
            data,
            rs: 1,
            cs: cols,
        }
    }

    /// Panics unless every element of an `r × c` matrix lies in the slice (overflow included).
    fn check(&self, r: usize, c: usize, what: &str) {
        if r > 0 && c > 0 {
            let last = ((r - 1).checked_mul(self.rs))
                .zip((c - 1).checked_mul(self.cs))
                .and_then(|(a, b)| a.checked_add(b));
            assert!(
                last.is_some_and(|l| l < self.data.len()),
                "gemm: {what} is not {r}×{c}"
            );
        }
    }
}

/// `dst[m, n] = (accumulate ? dst[m, n] : 0) + Σ_k lhs[m, k] · rhs[k, n]` with `dst` row-major, on
/// one thread (the chunks are the parallelism).
fn gemm(dst: &mut [f32], m: usize, n: usize, k: usize, lhs: View, rhs: View, accumulate: bool) {
    assert!(
        m.checked_mul(n).is_some_and(|l| dst.len() >= l),
        "gemm: dst is not {m}×{n}"
    );
    lhs.check(m, k, "lhs");
    rhs.check(k, n, "rhs");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            dst[..m * n].fill(0.0);
        }
        return;
    }
    // SAFETY: the checks above bound every index gemm reads (lhs, rhs: element (r, c) at
    // r·rs + c·cs, all inside their slices) or writes (dst [m, n] with strides (n, 1)).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            lhs.data.as_ptr(),
            lhs.cs as isize,
            lhs.rs as isize,
            rhs.data.as_ptr(),
            rhs.cs as isize,
            rhs.rs as isize,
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

fn dims4(t: &FlexTensor) -> [usize; 4] {
    let s = t.layout().shape();
    [s[0], s[1], s[2], s[3]]
}

impl Kind {
    fn taps(&self, w: &FlexTensor) -> Taps {
        let [_, _, kh, kw] = dims4(w);
        match self {
            Kind::Conv(o) => Taps {
                kernel: [kh, kw],
                stride: o.stride,
                pad: o.padding.map(|p| p.0),
                dilation: o.dilation,
            },
            Kind::Transposed(o) => Taps {
                kernel: [kh, kw],
                stride: o.stride,
                pad: o.padding,
                dilation: o.dilation,
            },
        }
    }

    /// The output side for an input side (burn's formulas); panics, naming the sizes, where the
    /// kernel does not fit (burn's op would fail there too).
    fn out_side(&self, t: &Taps, side: [usize; 2]) -> [usize; 2] {
        std::array::from_fn(|a| {
            let span = t.dilation[a] * t.kernel[a].saturating_sub(1);
            let (s, p) = (t.stride[a], t.pad[a]);
            let out = match self {
                Kind::Conv(_) => (side[a] + 2 * p)
                    .checked_sub(span + 1)
                    .map(|room| room / s + 1),
                Kind::Transposed(o) => side[a]
                    .checked_sub(1)
                    .and_then(|r| (r * s + span + o.padding_out[a] + 1).checked_sub(2 * p)),
            };
            out.filter(|&o| o > 0 && t.kernel[a] > 0).unwrap_or_else(|| {
                panic!(
                    "conv_gemm: a kernel of {} (dilation {}, padding {p}, stride {s}) does not fit an input of side {}",
                    t.kernel[a], t.dilation[a], side[a]
                )
            })
        })
    }

    /// The layer's output: a conv by [`conv_forward`], a transposed conv by
    /// [`conv_transpose_forward`].
    fn forward(&self, x: &FlexTensor, w: &FlexTensor, b: Option<&FlexTensor>) -> FlexTensor {
        let (x, w) = (contiguous(x), contiguous(w));
        let b = b.map(contiguous);
        let t = self.taps(&w);
        let [n, _, h, wd] = dims4(&x);
        let [w0, w1, _, _] = dims4(&w);
        let out = self.out_side(&t, [h, wd]);
        let (xs, ws, bs) = (values(&x), values(&w), b.as_ref().map(values));
        let (q, y) = match self {
            Kind::Conv(_) => (w0, conv_forward(xs, dims4(&x), ws, w0, bs, out, t)),
            Kind::Transposed(_) => (
                w1,
                conv_transpose_forward(xs, dims4(&x), ws, w1, bs, out, t),
            ),
        };
        flex(y, Shape::from(vec![n, q, out[0], out[1]]))
    }

    /// The input gradient: the other kernel of the two, with the layer's own weight.
    fn input_grad(&self, x_shape: [usize; 4], w: &FlexTensor, g: &FlexTensor) -> FlexTensor {
        let (g, w) = (contiguous(g), contiguous(w));
        let t = self.taps(&w);
        let [_, c, h, wd] = x_shape;
        let (gs, ws) = (values(&g), values(&w));
        let dx = match self {
            Kind::Conv(_) => conv_transpose_forward(gs, dims4(&g), ws, c, None, [h, wd], t),
            Kind::Transposed(_) => conv_forward(gs, dims4(&g), ws, c, None, [h, wd], t),
        };
        flex(dx, Shape::from(x_shape.to_vec()))
    }

    /// The kernel gradient by [`kernel_grad`], in the weight's layout.
    fn kernel_grad(&self, x: &FlexTensor, w: &FlexTensor, g: &FlexTensor) -> FlexTensor {
        let (g, x) = (contiguous(g), contiguous(x));
        let t = self.taps(w);
        let dw = match self {
            Kind::Conv(_) => kernel_grad(values(&x), dims4(&x), values(&g), dims4(&g), t),
            Kind::Transposed(_) => kernel_grad(values(&g), dims4(&g), values(&x), dims4(&x), t),
        };
        flex(dw, w.layout().shape().clone())
    }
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
            grads.register::<Flex>(p.id, kind.input_grad(dims4(&x), &weight, &g));
        }
        if let Some(p) = &parents[1] {
            grads.register::<Flex>(p.id, kind.kernel_grad(&x, &weight, &g));
        }
        if P == 3
            && let (Some(p), Some(b)) = (&parents[2], bias)
        {
            // burn's default: a sum over images and positions per channel.
            let db = match &kind {
                Kind::Conv(_) => Flex::conv2d_bias_backward(x, b, g),
                Kind::Transposed(_) => Flex::conv_transpose2d_bias_backward(x, b, g),
            };
            grads.register::<Flex>(p.id, db);
        }
    }
}

/// Where the op runs this module's kernels: f32 on burn-flex (autodiff or not), one group,
/// symmetric padding.
enum Path {
    Autodiff,
    Inner,
    Burn,
}

fn path(x: &Tensor<4>, w: &Tensor<4>, b: &Option<Tensor<1>>, groups: usize, sym: bool) -> Path {
    if groups != 1 || !sym {
        Path::Burn
    } else if is_ad_flex(x) && is_ad_flex(w) && b.as_ref().is_none_or(is_ad_flex) {
        Path::Autodiff
    } else if is_flex(x) && is_flex(w) && b.as_ref().is_none_or(is_flex) {
        Path::Inner
    } else {
        Path::Burn
    }
}

/// Runs `kind` on the inner device (acting): the forward only.
fn inner(kind: Kind, x: Tensor<4>, w: Tensor<4>, b: Option<Tensor<1>>) -> Tensor<4> {
    let x = x
        .try_into_primitive::<Flex>()
        .expect("path checked the device");
    let w = w
        .try_into_primitive::<Flex>()
        .expect("path checked the device");
    let b = b.map(|b| {
        b.try_into_primitive::<Flex>()
            .expect("path checked the device")
    });
    Tensor::from_primitive::<Flex>(kind.forward(&x, &w, b.as_ref()))
}

/// Runs `kind` as a graph node of this module's backward.
fn node(kind: Kind, x: Tensor<4>, w: Tensor<4>, b: Option<Tensor<1>>) -> Tensor<4> {
    let (x, nx) = primitive(x).into_parts();
    let (w, nw) = primitive(w).into_parts();
    let out = match b {
        Some(b) => {
            let (b, nb) = primitive(b).into_parts();
            let y = kind.forward(&x, &w, Some(&b));
            match ConvNode::<3>
                .prepare::<NoCheckpointing>([nx, nw, nb])
                .compute_bound()
                .stateful()
            {
                OpsKind::Tracked(prep) => {
                    let bias = Some(b);
                    prep.finish(
                        ConvState {
                            kind,
                            x,
                            weight: w,
                            bias,
                        },
                        y,
                    )
                }
                OpsKind::UnTracked(prep) => prep.finish(y),
            }
        }
        None => {
            let y = kind.forward(&x, &w, None);
            match ConvNode::<2>
                .prepare::<NoCheckpointing>([nx, nw])
                .compute_bound()
                .stateful()
            {
                OpsKind::Tracked(prep) => prep.finish(
                    ConvState {
                        kind,
                        x,
                        weight: w,
                        bias: None,
                    },
                    y,
                ),
                OpsKind::UnTracked(prep) => prep.finish(y),
            }
        }
    };
    Tensor::from_primitive::<AdFlex>(out)
}

/// burn's `conv2d`, or this module's kernels when `gemm` is set (on burn-flex; any other device runs
/// burn's op).
pub fn conv2d(
    x: Tensor<4>,
    w: Tensor<4>,
    b: Option<Tensor<1>>,
    o: ConvOptions<2>,
    gemm: bool,
) -> Tensor<4> {
    let sym = o.padding.iter().all(|p| p.0 == p.1);
    match path(&x, &w, &b, o.groups, sym) {
        Path::Autodiff if gemm => node(Kind::Conv(o), x, w, b),
        Path::Inner if gemm => inner(Kind::Conv(o), x, w, b),
        _ => burn_conv2d(x, w, b, o),
    }
}

/// burn's `conv_transpose2d`, or this module's kernels when `gemm` is set.
pub fn conv_transpose2d(
    x: Tensor<4>,
    w: Tensor<4>,
    b: Option<Tensor<1>>,
    o: ConvTransposeOptions<2>,
    gemm: bool,
) -> Tensor<4> {
    match path(&x, &w, &b, o.groups, true) {
        Path::Autodiff if gemm => node(Kind::Transposed(o), x, w, b),
        Path::Inner if gemm => inner(Kind::Transposed(o), x, w, b),
        _ => burn_conv_transpose2d(x, w, b, o),
    }
}

/// `conv.forward(x)`, by this module's kernels when `gemm` is set (valid padding only, the networks'
/// layers; any other padding runs burn's layer).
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

/// `deconv.forward(x)`, by this module's kernels when `gemm` is set.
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

    /// The same sums as burn's to float rounding (forward, input and kernel gradient); the bias
    /// gradient is burn's own, bit for bit.
    fn check(ours: [Vec<f32>; 4], burns: [Vec<f32>; 4], what: &str) {
        for (i, part) in ["forward", "input gradient", "kernel gradient"]
            .iter()
            .enumerate()
        {
            let e = rel_diff(&ours[i], &burns[i]);
            assert!(e < 1e-5, "{what}: {part} differs by {e} of its scale");
        }
        assert_eq!(ours[3], burns[3], "{what}: bias gradient");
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
    fn non_square_inputs_wide_padding_and_dilated_transposed_convs_match_burn() {
        let d = Device::flex().autodiff();
        // Convs: (x shape, kernel, stride, pad, dilation). On a 1×1 map a k5 p2 or k3 d2 p2 kernel
        // has taps with no column inside the input.
        for (xs, k, s, p, dil) in [
            ([2, 3, 1, 1], 5, 1, 2, 1),
            ([2, 3, 1, 1], 3, 1, 2, 2),
            ([3, 4, 7, 12], 3, 2, 1, 1),
            ([2, 2, 5, 9], 2, 1, 3, 2),
        ] {
            let x = tensor(xs, 1, &d);
            let w = tensor([5, xs[1], k, k], 2, &d);
            let b = tensor([5], 3, &d);
            let o = ConvOptions::new([s, s], [p, p], [dil, dil], 1);
            let f = |gemm| {
                let o = o.clone();
                move |x, w, b| conv2d(x, w, b, o.clone(), gemm)
            };
            let (ours, burns) = (
                grads(&f(true), &x, &w, Some(&b)),
                grads(&f(false), &x, &w, Some(&b)),
            );
            check(ours, burns, &format!("conv {xs:?} k{k} s{s} p{p} d{dil}"));
        }
        // Transposed convs: (x shape, kernel, stride, pad, out_pad, dilation).
        for (xs, k, s, p, op, dil) in [([2, 3, 4, 7], 3, 2, 1, 1, 2), ([2, 4, 1, 1], 5, 1, 2, 0, 1)]
        {
            let x = tensor(xs, 4, &d);
            let w = tensor([xs[1], 3, k, k], 5, &d);
            let o = ConvTransposeOptions::new([s, s], [p, p], [op, op], [dil, dil], 1);
            let f = |gemm| {
                let o = o.clone();
                move |x, w, b| conv_transpose2d(x, w, b, o.clone(), gemm)
            };
            let (ours, burns) = (
                grads(&f(true), &x, &w, None),
                grads(&f(false), &x, &w, None),
            );
            check(
                ours,
                burns,
                &format!("conv_transpose {xs:?} k{k} s{s} p{p} op{op} d{dil}"),
            );
        }
    }

    #[test]
    fn the_kernels_do_not_depend_on_the_thread_count() {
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
        // The forward kernels split the images into chunks by shape as well.
        let w = numbers(q * c * 4, 9);
        let fwd = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let y = conv_forward(&a, [n, c, side, side], &w, q, None, [12, 12], taps);
                let z = conv_transpose_forward(&b, [n, q, 12, 12], &w, c, None, [side, side], taps);
                (y, z)
            })
        };
        let one = fwd(1);
        assert_eq!(fwd(3), one);
        assert_eq!(fwd(8), one);
    }

    #[test]
    fn acting_on_the_inner_device_computes_what_training_computes() {
        // The same kernels on both devices, so a policy acts on the values it was trained on.
        let d = Device::flex().autodiff();
        let inner = Device::flex();
        let x = tensor([2, 3, 8, 8], 1, &d);
        let w = tensor([4, 3, 3, 3], 2, &d);
        let b = tensor([4], 3, &d);
        let o = ConvOptions::new([2, 2], [1, 1], [1, 1], 1);
        let conv = |x: &Tensor<4>, w: &Tensor<4>, b: &Tensor<1>| {
            vals(conv2d(
                x.clone(),
                w.clone(),
                Some(b.clone()),
                o.clone(),
                true,
            ))
        };
        let (xi, wi, bi) = (
            x.clone().to_device(&inner),
            w.clone().to_device(&inner),
            b.clone().to_device(&inner),
        );
        assert_eq!(conv(&xi, &wi, &bi), conv(&x, &w, &b));
        let wt = tensor([3, 4, 4, 4], 4, &d);
        let ot = ConvTransposeOptions::new([2, 2], [0, 0], [1, 1], [1, 1], 1);
        let convt = |x: &Tensor<4>, w: &Tensor<4>| {
            vals(conv_transpose2d(
                x.clone(),
                w.clone(),
                None,
                ot.clone(),
                true,
            ))
        };
        assert_eq!(convt(&xi, &wt.clone().to_device(&inner)), convt(&x, &wt));
        // With the flag off, burn's op on either device.
        assert_eq!(
            vals(conv2d(xi.clone(), wi.clone(), None, o.clone(), false)),
            vals(burn_conv2d(xi, wi, None, o))
        );
    }
}
