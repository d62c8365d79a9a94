//! Conv and transposed-conv layers as im2col / col2im + one GEMM per chunk of images (config
//! `gemm_convs`, on in every preset).
//!
//! *Why:* burn-flex 0.22 runs a conv, and a transposed conv, one image at a time: per image a GEMM
//! whose column count is that image's output positions (1, 4 or 36 on the inner layers of `quick`).
//! And burn computes both kernel gradients as another conv with batch and channels swapped and the
//! stride as dilation (`burn-backend` `conv2d_weight_grad_no_groups`): an im2col of `N·Ho·Wo` columns
//! per input channel and a GEMM with `kh·kw` (16) output columns; in a `quick` step the convs were
//! about half the time (`docs/experiments.md#gemm-convs`). Here every image-side product
//! is the textbook form over a chunk of images at once:
//! * a conv's forward and a transposed conv's input gradient: `im2col(a)` as `[C·kh·kw, n·Ho·Wo]`, one
//!   GEMM with the kernel ([`conv_forward`]);
//! * a transposed conv's forward and a conv's input gradient: one GEMM of the kernel with the chunk's
//!   input as `[C, n·H·W]` into columns, then a col2im ([`conv_transpose_forward`]);
//! * both kernel gradients: `im2col(a)`, transposed (`[n·Ho·Wo, C·kh·kw]`: the GEMM then packs
//!   contiguous runs, with the same bits, since gemm's arithmetic does not depend on operand
//!   strides), and the output gradient as `[Q, n·Ho·Wo]`, one GEMM accumulated over the chunks
//!   ([`kernel_grad`]). The forward's im2col stays untransposed: there the transposed form is slower
//!   (`docs/experiments.md#train-step-speed`).
//!
//! The bias gradient stays burn's (its default, a sum per channel). The rest are burn's sums in
//! another order: the same to float rounding (tested on every layer geometry the networks use),
//! which is why this is a config field (training curves differ from `false` from the rounding on;
//! ARCHITECTURE.md's invariant).
//! Chunks, and the parts a kernel gradient is summed in, depend on the shapes only, never on the
//! thread count, so the result is the same on 1 thread or 16. Acting (the inner device) runs the
//! same kernels, so a policy acts on what it was trained on, to rounding (bit for bit where the
//! batch is the same: gemm picks its kernel by shape).

use crate::kernels::fused::{AdFlex, contiguous, flex, is_ad_flex, is_flex, primitive, values};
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
use std::cell::RefCell;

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
    let geo = Geometry::new(a_shape, [ho, wo], t, true);
    let partials: Vec<Vec<f32>> = (0..parts)
        .into_par_iter()
        .map(|p| {
            let (c0, c1) = (p * chunks / parts, (p + 1) * chunks / parts);
            let mut acc = vec![0f32; out_len];
            let lens = [rows * per_chunk * plane, q * per_chunk * plane];
            with_scratch(lens, |cols, bm| {
                for ch in c0..c1 {
                    let n0 = ch * per_chunk;
                    let imgs = per_chunk.min(n - n0);
                    let k = imgs * plane;
                    geo.im2col_transposed(a, n0, imgs, &mut cols[..rows * k]);
                    gather(b, b_shape, n0, imgs, &mut bm[..q * k]);
                    // acc[q, r] (+)= Σ_k bm[q, k] · cols[k, r]
                    let (lhs, rhs) = (
                        View::rows(&bm[..q * k], k),
                        View::rows(&cols[..rows * k], rows),
                    );
                    gemm(&mut acc, q, rows, k, lhs, rhs, ch > c0);
                }
            });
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

thread_local! {
    /// Each thread's two scratch buffers (im2col columns, gathered inputs, GEMM outputs), kept
    /// between calls. *Why:* allocating them zeroed per chunk cost a memset per chunk
    /// (`docs/experiments.md#train-step-speed`). Every kernel writes the whole of the part it then
    /// reads (im2col, gather and a non-accumulating GEMM each overwrite their output), so a stale
    /// value never reaches a result.
    static SCRATCH: RefCell<[Vec<f32>; 2]> = const { RefCell::new([Vec::new(), Vec::new()]) };
}

/// Runs `f` on this thread's scratch buffers cut to `lens` (grown as needed, never shrunk). `f` must
/// not reenter the kernels (it runs no rayon task, so no other kernel can start on this thread).
fn with_scratch<R>(lens: [usize; 2], f: impl FnOnce(&mut [f32], &mut [f32]) -> R) -> R {
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        let [a, b] = &mut *s;
        for (v, &len) in [&mut *a, &mut *b].into_iter().zip(&lens) {
            if v.len() < len {
                v.resize(len, 0.0);
            }
        }
        f(&mut a[..lens[0]], &mut b[..lens[1]])
    })
}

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
    let geo = Geometry::new(a_shape, out, t, false);
    for_each_chunk(&mut y, per_chunk, q * plane, |n0, imgs, ys| {
        let k = imgs * plane;
        with_scratch([rows * k, q * k], |cols, dst| {
            geo.im2col(a, n0, imgs, cols);
            gemm(
                dst,
                q,
                k,
                rows,
                View::rows(w, rows),
                View::rows(cols, k),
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
    // Where each tap of each input position adds in the output plane (OUTSIDE: dropped).
    let index = tap_index([h, wd], out, t);
    let taps = kh * kw;
    debug_assert_eq!(index.len(), taps * plane);
    for_each_chunk(&mut y, per_chunk, q * out_plane, |n0, imgs, ys| {
        let k = imgs * plane;
        with_scratch([c * k, rows * k], |xm, cols| {
            gather(x, x_shape, n0, imgs, xm);
            // cols[(q, i, j), (l, y, x)] = Σ_c w[c, (q, i, j)] · xm[c, (l, y, x)]
            gemm(
                cols,
                rows,
                k,
                c,
                View::transposed(w, rows),
                View::rows(xm, k),
                false,
            );
            for l in 0..imgs {
                for qi in 0..q {
                    let dst = &mut ys[(l * q + qi) * out_plane..][..out_plane];
                    dst.fill(bias.map_or(0.0, |b| b[qi]));
                    col2im(cols, k, [qi * taps, l * plane], plane, &index, dst);
                }
            }
        });
    });
    y
}

/// What an im2col reads: the sampled tensor's shape and, per tap, where each output position reads,
/// in the order the im2col walks it (a kernel runs one of the two, so it builds one table).
struct Geometry {
    a_shape: [usize; 4],
    out_plane: usize,
    taps: usize,
    /// [`tap_index`]'s table, `[taps, Ho·Wo]`; transposed to `[Ho·Wo, taps]` when
    /// `position_major` (for [`Self::im2col_transposed`]).
    index: Vec<u32>,
    position_major: bool,
}

impl Geometry {
    fn new(a_shape: [usize; 4], out: [usize; 2], t: Taps, position_major: bool) -> Self {
        let (out_plane, taps) = (out[0] * out[1], t.kernel[0] * t.kernel[1]);
        let mut index = tap_index(out, [a_shape[2], a_shape[3]], t);
        if position_major {
            index = (0..out_plane * taps)
                .map(|i| index[(i % taps) * out_plane + i / taps])
                .collect();
        }
        Self {
            a_shape,
            out_plane,
            taps,
            index,
            position_major,
        }
    }

    /// `cols[r, l·Ho·Wo + y·Wo + x]` for row `r = (c, i, j)` and image `n0 + l`: the value tap (i, j)
    /// reads at output position (y, x), or 0 in the padding.
    fn im2col(&self, a: &[f32], n0: usize, imgs: usize, cols: &mut [f32]) {
        debug_assert!(!self.position_major, "im2col walks a tap-major table");
        let [_, c, h, w] = self.a_shape;
        let (plane, op) = (h * w, self.out_plane);
        let k = imgs * op;
        for ci in 0..c {
            for (tap, index) in self.index.chunks_exact(op).enumerate() {
                let r = ci * self.taps + tap;
                let row = &mut cols[r * k..(r + 1) * k];
                for (l, img) in row.chunks_exact_mut(op).enumerate() {
                    let src = &a[((n0 + l) * c + ci) * plane..][..plane];
                    // OUTSIDE is past every plane, so `get` is the padding test too.
                    for (d, &ix) in img.iter_mut().zip(index) {
                        *d = src.get(ix as usize).copied().unwrap_or(0.0);
                    }
                }
            }
        }
    }

    /// [`Self::im2col`] transposed: `cols[l·Ho·Wo + y·Wo + x, r]`, each column's values contiguous
    /// (the kernel gradient's GEMM then packs contiguous runs instead of gathering at stride k).
    fn im2col_transposed(&self, a: &[f32], n0: usize, imgs: usize, cols: &mut [f32]) {
        let [_, c, h, w] = self.a_shape;
        let (plane, op, taps) = (h * w, self.out_plane, self.taps);
        let rows = c * taps;
        debug_assert_eq!(cols.len(), imgs * op * rows);
        debug_assert!(
            self.position_major,
            "im2col_transposed walks a position-major table"
        );
        // Position-major, so each column is written in one contiguous run (rows of 500+ values at
        // `paper`, where a tap-major loop writing at stride `rows` is slower).
        for (l, img) in cols.chunks_exact_mut(op * rows).enumerate() {
            let image = &a[(n0 + l) * c * plane..][..c * plane];
            for (col, index) in img
                .chunks_exact_mut(rows)
                .zip(self.index.chunks_exact(taps))
            {
                for (chan, src) in col.chunks_exact_mut(taps).zip(image.chunks_exact(plane)) {
                    for (d, &ix) in chan.iter_mut().zip(index) {
                        *d = src.get(ix as usize).copied().unwrap_or(0.0);
                    }
                }
            }
        }
    }
}

/// `dst[index[t·P + p]] += cols[(row0 + t)·k + col0 + p]` for each tap t and position p < P =
/// `plane` (one image's; targets at [`OUTSIDE`] dropped), taps in order: one image and channel of a
/// col2im. A tap adds at most once to each value, so each value's sum runs over the taps in (i, j)
/// order.
fn col2im(
    cols: &[f32],
    k: usize,
    [row0, col0]: [usize; 2],
    plane: usize,
    index: &[u32],
    dst: &mut [f32],
) {
    for (tap, index) in index.chunks_exact(plane).enumerate() {
        let src = &cols[(row0 + tap) * k + col0..][..plane];
        for (&o, &v) in index.iter().zip(src) {
            if let Some(d) = dst.get_mut(o as usize) {
                *d += v;
            }
        }
    }
}

/// A tap's target outside the plane (the padding), larger than any plane's length.
const OUTSIDE: u32 = u32::MAX;

/// `index[(i·kw + j)·H·W + y·W + x]`: where tap (i, j) at position (y, x) of a `from` plane `[H, W]`
/// lands in a `to` plane: `(y·s + i·d − p, x·s + j·d − p)` as an offset, or [`OUTSIDE`]. For an
/// im2col `from` is the output side and `to` the input's (where an output position reads); for a
/// col2im `from` is the input side and `to` the output's (where an input position adds).
/// *Why a table:* the inner layers' rows are 1 to 15 values long, and per-row bounds and loop
/// set-up cost more than the copy (perf); one flat gather or scatter per image has neither.
fn tap_index(from: [usize; 2], to: [usize; 2], t: Taps) -> Vec<u32> {
    let Taps {
        kernel: [kh, kw],
        stride: [sh, sw],
        pad: [ph, pw],
        dilation: [dh, dw],
    } = t;
    assert!(
        to[0] * to[1] < OUTSIDE as usize,
        "conv_gemm: a plane of {to:?} is too large"
    );
    let at = |o: usize, s: usize, tap: usize, d: usize, p: usize, len: usize| {
        (o * s + tap * d).checked_sub(p).filter(|&v| v < len)
    };
    let mut index = Vec::with_capacity(kh * kw * from[0] * from[1]);
    for i in 0..kh {
        for j in 0..kw {
            for y in 0..from[0] {
                for x in 0..from[1] {
                    let pos = at(y, sh, i, dh, ph, to[0]).zip(at(x, sw, j, dw, pw, to[1]));
                    index.push(pos.map_or(OUTSIDE, |(ty, tx)| (ty * to[1] + tx) as u32));
                }
            }
        }
    }
    index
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
        crate::kernels::to_vec(t)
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

    /// Geometries for the data-movement checks: the networks' (quick's stride-2 k4, the sub-pixel
    /// layer's k3 padding 2, 1×1 outputs), stride 3, dilation, non-square, and padding wider than
    /// the map.
    fn movement_cases() -> Vec<([usize; 2], Taps)> {
        let t = |k: [usize; 2], s: [usize; 2], p: [usize; 2], d: [usize; 2]| Taps {
            kernel: k,
            stride: s,
            pad: p,
            dilation: d,
        };
        vec![
            ([15, 15], t([4, 4], [2, 2], [0, 0], [1, 1])),
            ([14, 14], t([3, 3], [1, 1], [2, 2], [1, 1])),
            ([2, 2], t([2, 2], [1, 1], [0, 0], [1, 1])),
            ([17, 11], t([4, 3], [3, 2], [1, 0], [1, 2])),
            ([1, 1], t([5, 5], [1, 1], [2, 2], [1, 1])),
        ]
    }

    /// The value tap (i, j) of channel c reads at output (y, x) of image l, straight from the formula.
    fn plain_read(a: &[f32], shape: [usize; 4], [l, c, i, j, y, x]: [usize; 6], t: Taps) -> f32 {
        let [_, ch, h, w] = shape;
        let iy = (y * t.stride[0] + i * t.dilation[0]) as isize - t.pad[0] as isize;
        let ix = (x * t.stride[1] + j * t.dilation[1]) as isize - t.pad[1] as isize;
        if iy < 0 || ix < 0 || iy >= h as isize || ix >= w as isize {
            0.0
        } else {
            a[((l * ch + c) * h + iy as usize) * w + ix as usize]
        }
    }

    /// im2col and col2im move (and, col2im, add in tap order) exactly the values the formulas name,
    /// compared with `==`: they are data movement, so any rewrite of them must keep every bit.
    #[test]
    fn im2col_and_col2im_are_the_plain_formulas_bit_for_bit() {
        for (side, t) in movement_cases() {
            let [kh, kw] = t.kernel;
            let (n, c, n0, imgs) = (5, 3, 1, 3);
            let shape = [n, c, side[0], side[1]];
            let out =
                Kind::Conv(ConvOptions::new(t.stride, t.pad, t.dilation, 1)).out_side(&t, side);
            let a = numbers(shape.iter().product(), 3);
            let op = out[0] * out[1];
            let k = imgs * op;
            let mut cols = vec![f32::NAN; c * kh * kw * k];
            Geometry::new(shape, out, t, false).im2col(&a, n0, imgs, &mut cols);
            let rows = c * kh * kw;
            let mut cols_t = vec![f32::NAN; rows * k];
            Geometry::new(shape, out, t, true).im2col_transposed(&a, n0, imgs, &mut cols_t);
            for (r, kk) in (0..rows).flat_map(|r| (0..k).map(move |kk| (r, kk))) {
                let (x, y) = (cols[r * k + kk], cols_t[kk * rows + r]);
                assert_eq!(x.to_bits(), y.to_bits(), "im2col_transposed {side:?} {t:?}");
            }
            for ci in 0..c {
                for (i, j) in (0..kh).flat_map(|i| (0..kw).map(move |j| (i, j))) {
                    for l in 0..imgs {
                        for (y, x) in (0..out[0]).flat_map(|y| (0..out[1]).map(move |x| (y, x))) {
                            let got = cols[((ci * kh + i) * kw + j) * k + l * op + y * out[1] + x];
                            let want = plain_read(&a, shape, [n0 + l, ci, i, j, y, x], t);
                            assert_eq!(got.to_bits(), want.to_bits(), "im2col {side:?} {t:?}");
                        }
                    }
                }
            }
            // col2im: the transposed direction, from a plane of `out` onto a plane of `side`.
            let plane = op;
            let index = tap_index(out, side, t);
            let cols = numbers(kh * kw * k, 4);
            let (row0, col0) = (0, op);
            let mut got = vec![0.25f32; side[0] * side[1]];
            col2im(&cols, k, [row0, col0], plane, &index, &mut got);
            let mut want = vec![0.25f32; side[0] * side[1]];
            for (i, j) in (0..kh).flat_map(|i| (0..kw).map(move |j| (i, j))) {
                for (y, x) in (0..out[0]).flat_map(|y| (0..out[1]).map(move |x| (y, x))) {
                    let oy = (y * t.stride[0] + i * t.dilation[0]) as isize - t.pad[0] as isize;
                    let ox = (x * t.stride[1] + j * t.dilation[1]) as isize - t.pad[1] as isize;
                    if oy >= 0 && ox >= 0 && oy < side[0] as isize && ox < side[1] as isize {
                        let v = cols[(i * kw + j) * k + col0 + y * out[1] + x];
                        want[oy as usize * side[1] + ox as usize] += v;
                    }
                }
            }
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "col2im {side:?} {t:?}");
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
