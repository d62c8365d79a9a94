//! Fused autodiff ops for burn-flex: ELU and the GRU cell's gates as one graph node each, with a
//! hand-written backward (design and derivations: `dlc/docs/fused-ops.md`).
//!
//! Why: burn builds ELU from 5 autodiff nodes and the GRU gate arithmetic from 18 (6 `narrow`s whose
//! backward zero-fills a full-width gradient each). Every node costs a graph lock, an allocation and
//! a tape step, which at `quick`'s small tensors is most of the work.
//!
//! Both ops reproduce the composition's IEEE operations one for one, so the forward is bit-identical
//! to it and so is each op's gradient; tests compare them with `==`. Only on an f32 tensor of
//! `Device::flex().autodiff()` is the fused path taken: anything else (the inner acting device, wgpu,
//! a checkpointing device) runs the composition unchanged.

use burn::backend::autodiff::{
    Autodiff,
    checkpoint::{base::Checkpointer, strategy::NoCheckpointing},
    grads::Gradients,
    ops::{Backward, Ops, OpsKind, unary},
};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::FloatTensorOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{DispatchDevice, Flex};
use burn::tensor::activation::{relu, sigmoid, tanh};
use burn::tensor::{DType, GradientCheckpointingStrategy, Shape, Tensor, TensorData};

pub(crate) type AdFlex = Autodiff<Flex, NoCheckpointing>;

/// True for the tensors the fused ops handle: f32 on burn-flex with autodiff and no checkpointing.
pub(crate) fn is_ad_flex<const D: usize>(t: &Tensor<D>) -> bool {
    if t.dtype() != DType::F32 {
        return false;
    }
    match t.device().as_dispatch() {
        DispatchDevice::Autodiff(ad) => {
            ad.gradient_checkpointing_strategy() == GradientCheckpointingStrategy::Disabled
                && matches!(**ad, DispatchDevice::Flex(_))
        }
        _ => false,
    }
}

/// True for f32 tensors on plain burn-flex (no autodiff: acting).
pub(crate) fn is_flex<const D: usize>(t: &Tensor<D>) -> bool {
    t.dtype() == DType::F32 && matches!(t.device().as_dispatch(), DispatchDevice::Flex(_))
}

/// The autodiff primitive of a tensor [`is_ad_flex`] accepted.
pub(crate) fn primitive<const D: usize>(t: Tensor<D>) -> FloatTensor<AdFlex> {
    t.try_into_primitive::<AdFlex>()
        .expect("is_ad_flex checked the device and dtype")
}

/// The values of a flex tensor in row-major order (a copy only when it is a strided view).
pub(crate) fn contiguous(t: &FlexTensor) -> FlexTensor {
    if t.as_slice::<f32>().is_some() {
        t.clone()
    } else {
        t.to_contiguous()
    }
}

pub(crate) fn values(t: &FlexTensor) -> &[f32] {
    t.as_slice::<f32>()
        .expect("an f32 tensor made contiguous by `contiguous`")
}

pub(crate) fn flex(v: Vec<f32>, shape: Shape) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(v, shape))
}

// ---------------------------------------------------------------------------------------------
// ELU
// ---------------------------------------------------------------------------------------------

/// ELU (α = 1) as `relu(x) + exp(min(x, 0)) − 1`: the composition `nets::elu` used before fusing,
/// kept for the devices the fused op does not handle and as the tests' reference.
pub fn elu_composed<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    relu(x.clone()) + x.clamp_max(0.0).exp().sub_scalar(1.0)
}

/// `exp(min(x, 0))` exactly as `clamp_max(0)` then `exp` computes it: NaN and negatives pass to
/// `exp`, everything else is clamped to 0 and `expf(0)` is exactly 1.
#[inline]
fn elu_slope(v: f32) -> f32 {
    if v.is_nan() || v < 0.0 { v.exp() } else { 1.0 }
}

/// `relu(x) + (e − 1)`: one of the two terms is an exact zero, so this is the composition's value.
#[inline]
fn elu_value(v: f32, e: f32) -> f32 {
    if v > 0.0 { v } else { e - 1.0 }
}

#[derive(Debug)]
struct EluBackward;

impl Backward<Flex, 1> for EluBackward {
    /// The slope `exp(min(x, 0))`, kept from the forward pass (the composition recomputes it; the
    /// value is the same).
    type State = FlexTensor;

    fn backward(self, ops: Ops<FlexTensor, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let slope = ops.state;
        // The composition sums g·[x > 0] (relu) and g·exp(min(x, 0))·[x ≤ 0] (clamp, exp): one of
        // them is an exact zero, so the sum is g·slope.
        unary::<Flex, _>(ops.parents, ops.node, grads, |g| Flex::float_mul(g, slope));
    }
}

/// The slopes `exp(min(x, 0))` of `xs`: glibc's `expf`, or with `simd` the vector `exp` of
/// `kernels::vmath` (which gives exactly 1 at 0, as `expf` does).
fn elu_slopes(xs: &[f32], simd: bool) -> Vec<f32> {
    if !simd {
        return xs.iter().map(|&v| elu_slope(v)).collect();
    }
    let mut s: Vec<f32> = xs
        .iter()
        .map(|&v| if v.is_nan() || v < 0.0 { v } else { 0.0 })
        .collect();
    crate::kernels::vmath::exp_in_place(&mut s);
    s
}

/// The ELU's values from the inputs and their slopes.
fn elu_values(xs: &[f32], slope: &[f32]) -> Vec<f32> {
    xs.iter()
        .zip(slope)
        .map(|(&v, &e)| elu_value(v, e))
        .collect()
}

/// ELU (α = 1), which never evaluates `exp` of a positive number (see `nets::elu`). With `simd`
/// (config `simd_math`) the exponential is `kernels::vmath`'s, on burn-flex with and without
/// autodiff alike (training and acting compute the same values); elsewhere it is burn's.
pub fn elu<const D: usize>(x: Tensor<D>, simd: bool) -> Tensor<D> {
    if simd && is_flex(&x) {
        let (device, dims) = (x.device(), x.dims());
        let xs = crate::kernels::to_vec(x);
        let y = elu_values(&xs, &elu_slopes(&xs, true));
        return Tensor::from_data(TensorData::new(y, dims), &device);
    }
    if !is_ad_flex(&x) {
        return elu_composed(x);
    }
    let (x, node) = primitive(x).into_parts();
    let x = contiguous(&x);
    let xs = values(&x);
    let shape = x.layout().shape().clone();
    let slope = elu_slopes(xs, simd);
    let y = elu_values(xs, &slope);
    let out = match EluBackward
        .prepare::<NoCheckpointing>([node])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish(flex(slope, shape.clone()), flex(y, shape)),
        OpsKind::UnTracked(prep) => prep.finish(flex(y, shape)),
    };
    Tensor::from_primitive::<AdFlex>(out)
}

// ---------------------------------------------------------------------------------------------
// GRU gates
// ---------------------------------------------------------------------------------------------

/// The GRU cell after its two linear layers (Cho et al. 2014, as `nets::GruCell` documents):
/// `r = σ(gx_r + gh_r)`, `z = σ(gx_z + gh_z)`, `c = tanh(gx_c + r⊙gh_c)`, `h' = z⊙h + (1 − z)⊙c`,
/// where `gx`, `gh` are `[M, 3n]` (blocks r, z, c) and `h` is `[M, n]`. The composition the fused op
/// replaces, kept as its reference and fallback.
pub fn gru_gates_composed(gx: Tensor<2>, gh: Tensor<2>, h: Tensor<2>, n: usize) -> Tensor<2> {
    let r = sigmoid(gx.clone().narrow(1, 0, n) + gh.clone().narrow(1, 0, n));
    let z = sigmoid(gx.clone().narrow(1, n, n) + gh.clone().narrow(1, n, n));
    let c = tanh(gx.narrow(1, 2 * n, n) + r * gh.narrow(1, 2 * n, n));
    z.clone() * h + (z.neg().add_scalar(1.0)) * c
}

/// burn-flex's sigmoid, verbatim (`burn-flex/src/ops/activation.rs`): the fused forward must give
/// its bits, not those of `1 / (1 + exp(−x))`.
#[inline]
fn sigmoid_f32(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

#[derive(Debug)]
struct GruBackward {
    n: usize,
}

#[derive(Clone, Debug)]
struct GruState {
    /// `[M, 3n]`: the gate values r, z, c of the forward pass.
    rzc: FlexTensor,
    /// `[M, 3n]`, contiguous: the hidden layer's output (its c block is r's partner).
    gh: FlexTensor,
    /// `[M, n]`, contiguous: the previous state.
    h: FlexTensor,
}

impl Backward<Flex, 3> for GruBackward {
    type State = GruState;

    fn backward(self, ops: Ops<GruState, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let n = self.n;
        let [p_gx, p_gh, p_h] = ops.parents;
        let g = contiguous(&grads.consume::<Flex>(&ops.node));
        let g = values(&g);
        let st = ops.state;
        let (rzc, gh, h) = (values(&st.rzc), values(&st.gh), values(&st.h));
        let m = g.len() / n;
        let gates = p_gx.is_some() || p_gh.is_some();
        let mut dgx = vec![0f32; if gates { 3 * n * m } else { 0 }];
        let mut dgh = vec![0f32; if p_gh.is_some() { 3 * n * m } else { 0 }];
        let mut dh = vec![0f32; if p_h.is_some() { n * m } else { 0 }];
        // Each line is the composition's backward of one node, in the same IEEE operations (burn's
        // `Mul`: grad·other; `Neg`: −grad; tanh: grad·((−c²) + 1); flex's sigmoid_backward:
        // grad·s·(1 − s)). z has two consumers, so its gradient is a sum of two terms, and a sum of
        // two terms does not depend on their order.
        for b in 0..m {
            let o = 3 * n * b;
            for j in 0..n {
                let k = b * n + j;
                let (r, z, c, gg) = (rzc[o + j], rzc[o + n + j], rzc[o + 2 * n + j], g[k]);
                if !dh.is_empty() {
                    dh[k] = gg * z;
                }
                if gates {
                    let dc = gg * (1.0 - z);
                    let dz = gg * h[k] + -(gg * c);
                    let dac = dc * (1.0 - c * c);
                    let dr = dac * gh[o + 2 * n + j];
                    let daz = dz * z * (1.0 - z);
                    let dar = dr * r * (1.0 - r);
                    dgx[o + j] = dar;
                    dgx[o + n + j] = daz;
                    dgx[o + 2 * n + j] = dac;
                    if !dgh.is_empty() {
                        dgh[o + j] = dar;
                        dgh[o + n + j] = daz;
                        dgh[o + 2 * n + j] = dac * r;
                    }
                }
            }
        }
        let wide = st.gh.layout().shape().clone();
        let narrow = st.h.layout().shape().clone();
        if let Some(p) = p_gx {
            grads.register::<Flex>(p.id, flex(dgx, wide.clone()));
        }
        if let Some(p) = p_gh {
            grads.register::<Flex>(p.id, flex(dgh, wide));
        }
        if let Some(p) = p_h {
            grads.register::<Flex>(p.id, flex(dh, narrow));
        }
    }
}

/// The gates' forward pass on row-major values: (h', the gate values r, z, c as `[M, 3n]`). With
/// `simd` the sigmoids and the tanh are `kernels::vmath`'s, else burn-flex's sigmoid and glibc's
/// `tanhf`.
fn gru_values(sx: &[f32], sg: &[f32], sh: &[f32], n: usize, simd: bool) -> (Vec<f32>, Vec<f32>) {
    let m = sh.len() / n;
    assert_eq!(sx.len(), 3 * n * m, "gru_gates: gx must be [M, 3n]");
    assert_eq!(sg.len(), 3 * n * m, "gru_gates: gh must be [M, 3n]");
    let mut out = vec![0f32; m * n];
    let mut rzc = vec![0f32; 3 * n * m];
    if simd {
        use crate::kernels::vmath::{sigmoid_in_place, tanh_in_place};
        // r and z side by side per row, as in gx: one vector pass over both.
        let mut rz = vec![0f32; 2 * n * m];
        for b in 0..m {
            let (o, q) = (3 * n * b, 2 * n * b);
            for j in 0..2 * n {
                rz[q + j] = sx[o + j] + sg[o + j];
            }
        }
        sigmoid_in_place(&mut rz);
        let mut c = vec![0f32; n * m];
        for b in 0..m {
            let (o, q) = (3 * n * b, 2 * n * b);
            for j in 0..n {
                c[b * n + j] = sx[o + 2 * n + j] + rz[q + j] * sg[o + 2 * n + j];
            }
        }
        tanh_in_place(&mut c);
        for b in 0..m {
            let (o, q) = (3 * n * b, 2 * n * b);
            for j in 0..n {
                let (r, z, cc) = (rz[q + j], rz[q + n + j], c[b * n + j]);
                out[b * n + j] = z * sh[b * n + j] + (1.0 - z) * cc;
                rzc[o + j] = r;
                rzc[o + n + j] = z;
                rzc[o + 2 * n + j] = cc;
            }
        }
        return (out, rzc);
    }
    for b in 0..m {
        let o = 3 * n * b;
        for j in 0..n {
            let r = sigmoid_f32(sx[o + j] + sg[o + j]);
            let z = sigmoid_f32(sx[o + n + j] + sg[o + n + j]);
            let c = (sx[o + 2 * n + j] + r * sg[o + 2 * n + j]).tanh();
            // (−z) + 1 is 1 − z exactly.
            out[b * n + j] = z * sh[b * n + j] + (1.0 - z) * c;
            rzc[o + j] = r;
            rzc[o + n + j] = z;
            rzc[o + 2 * n + j] = c;
        }
    }
    (out, rzc)
}

/// The GRU gates as one autodiff node (same values and gradients as [`gru_gates_composed`]). With
/// `simd` (config `simd_math`) the sigmoids and the tanh are `kernels::vmath`'s, on burn-flex with
/// and without autodiff alike.
pub fn gru_gates(gx: Tensor<2>, gh: Tensor<2>, h: Tensor<2>, n: usize, simd: bool) -> Tensor<2> {
    if simd && is_flex(&gx) && is_flex(&gh) && is_flex(&h) {
        let (device, dims) = (h.device(), h.dims());
        let v = crate::kernels::to_vec::<2>;
        let (out, _) = gru_values(&v(gx), &v(gh), &v(h), n, true);
        return Tensor::from_data(TensorData::new(out, dims), &device);
    }
    // Check all three before consuming any: `try_into_primitive` takes its tensor.
    if !(is_ad_flex(&gx) && is_ad_flex(&gh) && is_ad_flex(&h)) {
        return gru_gates_composed(gx, gh, h, n);
    }
    let (gx, g0) = primitive(gx).into_parts();
    let (gh, g1) = primitive(gh).into_parts();
    let (h, g2) = primitive(h).into_parts();
    let (gx, gh, h) = (contiguous(&gx), contiguous(&gh), contiguous(&h));
    let (out, rzc) = gru_values(values(&gx), values(&gh), values(&h), n, simd);
    let out = flex(out, h.layout().shape().clone());
    let res = match (GruBackward { n })
        .prepare::<NoCheckpointing>([g0, g1, g2])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => {
            let rzc = flex(rzc, gx.layout().shape().clone());
            prep.finish(GruState { rzc, gh, h }, out)
        }
        OpsKind::UnTracked(prep) => prep.finish(out),
    };
    Tensor::from_primitive::<AdFlex>(res)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Device;

    fn ad() -> Device {
        Device::flex().autodiff()
    }

    fn bits<const D: usize>(t: &Tensor<D>) -> Vec<u32> {
        vals(t).iter().map(|v| v.to_bits()).collect()
    }

    /// Values compared as numbers (+0 = −0): a composition's zero-padded sums can flip the sign
    /// of an exact zero, which changes no later result.
    fn vals<const D: usize>(t: &Tensor<D>) -> Vec<f32> {
        crate::kernels::to_vec(t.clone())
    }

    fn inputs(n: usize, seed: u64) -> Vec<f32> {
        // Deterministic spread over ±8 plus the edge cases the ELU branch must agree on.
        let mut s = seed;
        let mut v: Vec<f32> = (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 16.0
            })
            .collect();
        for (i, e) in [0.0, -0.0, -20.0, 100.0, -100.0, 1e-30, -1e-30]
            .into_iter()
            .enumerate()
        {
            if i < v.len() {
                v[i] = e;
            }
        }
        v
    }

    #[test]
    fn fused_elu_equals_the_composition_in_value_and_gradient() {
        let d = ad();
        let x = Tensor::<2>::from_data(TensorData::new(inputs(6 * 7, 1), [6, 7]), &d);
        let w = Tensor::<2>::from_data(TensorData::new(inputs(6 * 7, 2), [6, 7]), &d);
        let run = |f: fn(Tensor<2>) -> Tensor<2>| {
            let x = x.clone().require_grad();
            let y = f(x.clone());
            let grads = (y.clone() * w.clone()).sum().backward();
            (y, x.grad(&grads).unwrap())
        };
        let (y0, g0) = run(elu_composed::<2>);
        let (y1, g1) = run(|x| elu(x, false));
        assert_eq!(bits(&y1), bits(&y0), "forward");
        assert_eq!(vals(&g1), vals(&g0), "gradient");
    }

    #[test]
    fn fused_elu_forward_of_untracked_and_inner_tensors_is_the_composition() {
        let d = ad();
        let v = inputs(20, 3);
        let x = Tensor::<1>::from_data(TensorData::new(v.clone(), [20]), &d);
        assert_eq!(bits(&elu(x.clone(), false)), bits(&elu_composed(x)));
        let inner = Device::flex();
        let x = Tensor::<1>::from_data(TensorData::new(v, [20]), &inner);
        assert_eq!(bits(&elu(x.clone(), false)), bits(&elu_composed(x)));
    }

    fn gru_plain(gx: Tensor<2>, gh: Tensor<2>, h: Tensor<2>, n: usize) -> Tensor<2> {
        gru_gates(gx, gh, h, n, false)
    }

    fn gru_simd(gx: Tensor<2>, gh: Tensor<2>, h: Tensor<2>, n: usize) -> Tensor<2> {
        gru_gates(gx, gh, h, n, true)
    }

    fn rel(a: &[f32], b: &[f32]) -> f32 {
        let d: f32 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
        let n: f32 = b.iter().map(|y| y * y).sum();
        (d / n.max(1e-30)).sqrt()
    }

    /// With `simd` the ELU and the gates are within f32 rounding of glibc's, their gradients too,
    /// and acting (plain burn-flex) computes training's values bit for bit.
    #[test]
    fn simd_elu_and_gates_are_close_to_glibcs_and_the_same_for_acting() {
        let d = ad();
        let inner = Device::flex();
        let v = inputs(6 * 7, 12);
        let x = Tensor::<2>::from_data(TensorData::new(v.clone(), [6, 7]), &d);
        let w = Tensor::<2>::from_data(TensorData::new(inputs(6 * 7, 13), [6, 7]), &d);
        let run = |simd: bool| {
            let x = x.clone().require_grad();
            let y = elu(x.clone(), simd);
            let grads = (y.clone() * w.clone()).sum().backward();
            (vals(&y), vals(&x.grad(&grads).unwrap()))
        };
        let ((y0, g0), (y1, g1)) = (run(false), run(true));
        assert!(rel(&y1, &y0) < 1e-6 && rel(&g1, &g0) < 1e-6, "elu");
        let xi = Tensor::<2>::from_data(TensorData::new(v, [6, 7]), &inner);
        assert_eq!(
            vals(&elu(xi, true))
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            y1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "acting's ELU is training's"
        );

        let (m, n) = (5, 12);
        let t = |v: Vec<f32>, s: [usize; 2], dev: &Device| {
            Tensor::<2>::from_data(TensorData::new(v, s), dev)
        };
        let raw = [
            (inputs(m * 3 * n, 14), [m, 3 * n]),
            (inputs(m * 3 * n, 15), [m, 3 * n]),
            (inputs(m * n, 16), [m, n]),
        ];
        let ins = raw.clone().map(|(v, s)| t(v, s, &d));
        let wg = t(inputs(m * n, 17), [m, n], &d);
        let (y0, g0) = gru_run(gru_plain, &ins, [true; 3], &wg, n);
        let (y1, g1) = gru_run(gru_simd, &ins, [true; 3], &wg, n);
        assert!(rel(&vals(&y1), &vals(&y0)) < 1e-6, "gates");
        for (a, b) in g1.iter().zip(&g0) {
            let (a, b) = (vals(a.as_ref().unwrap()), vals(b.as_ref().unwrap()));
            assert!(rel(&a, &b) < 1e-5, "gate gradients");
        }
        let [a, b, c] = raw.map(|(v, s)| t(v, s, &inner));
        assert_eq!(
            vals(&gru_gates(a, b, c, n, true))
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            vals(&y1).iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "acting's gates are training's"
        );
    }

    /// Runs the gates on the given inputs; `track` says which of gx, gh, h require gradients.
    fn gru_run(
        f: fn(Tensor<2>, Tensor<2>, Tensor<2>, usize) -> Tensor<2>,
        ins: &[Tensor<2>; 3],
        track: [bool; 3],
        w: &Tensor<2>,
        n: usize,
    ) -> (Tensor<2>, Vec<Option<Tensor<2>>>) {
        let ins: Vec<Tensor<2>> = ins
            .iter()
            .zip(track)
            .map(|(t, tr)| {
                if tr {
                    t.clone().require_grad()
                } else {
                    t.clone()
                }
            })
            .collect();
        let y = f(ins[0].clone(), ins[1].clone(), ins[2].clone(), n);
        if !track.contains(&true) {
            return (y, vec![None, None, None]);
        }
        let grads = (y.clone() * w.clone()).sum().backward();
        let g = ins
            .iter()
            .zip(track)
            .map(|(t, tr)| tr.then(|| t.grad(&grads).unwrap()))
            .collect();
        (y, g)
    }

    #[test]
    fn fused_gru_gates_equal_the_composition_in_value_and_every_gradient() {
        let d = ad();
        let (m, n) = (5, 4);
        let t = |v: Vec<f32>, s: [usize; 2]| Tensor::<2>::from_data(TensorData::new(v, s), &d);
        let ins = [
            t(inputs(m * 3 * n, 4), [m, 3 * n]),
            t(inputs(m * 3 * n, 5), [m, 3 * n]),
            t(inputs(m * n, 6), [m, n]),
        ];
        let w = t(inputs(m * n, 7), [m, n]);
        for track in [
            [true, true, true],
            [true, true, false],
            [false, true, true],
            [true, false, false],
            [false, false, true],
            [false, false, false],
        ] {
            let (y0, g0) = gru_run(gru_gates_composed, &ins, track, &w, n);
            let (y1, g1) = gru_run(gru_plain, &ins, track, &w, n);
            assert_eq!(bits(&y1), bits(&y0), "forward, tracked {track:?}");
            for (i, (a, b)) in g1.iter().zip(&g0).enumerate() {
                assert_eq!(
                    a.as_ref().map(vals),
                    b.as_ref().map(vals),
                    "gradient of input {i}, tracked {track:?}"
                );
            }
        }
    }

    #[test]
    fn fused_gru_gates_take_strided_views() {
        // A transposed tensor is a strided view: the fused op must read it in logical order.
        let d = ad();
        let (m, n) = (3, 2);
        let t = |v: Vec<f32>, s: [usize; 2]| Tensor::<2>::from_data(TensorData::new(v, s), &d);
        let gx = t(inputs(m * 3 * n, 8), [3 * n, m]).transpose();
        let gh = t(inputs(m * 3 * n, 9), [m, 3 * n]);
        let h = t(inputs(m * n, 10), [n, m]).transpose();
        let w = t(inputs(m * n, 11), [m, n]);
        let ins = [gx, gh, h];
        let (y0, g0) = gru_run(gru_gates_composed, &ins, [true; 3], &w, n);
        let (y1, g1) = gru_run(gru_plain, &ins, [true; 3], &w, n);
        assert_eq!(bits(&y1), bits(&y0));
        for (a, b) in g1.iter().zip(&g0) {
            assert_eq!(a.as_ref().map(vals), b.as_ref().map(vals));
        }
    }
}
