//! Building blocks (`docs/dlc.md#networks`): dense stacks, a one-step GRU cell, the conv encoder,
//! the deconv decoder, Gaussian helpers, and the module mappers that initialise, freeze and read
//! parameters.
//!
//! Tensors are `burn::Tensor<D>` on whatever device the model was built on (flex CPU by default).

use crate::config::ConvLayer;
use crate::rng::Rng;
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::nn::conv::{Conv2d, Conv2dConfig, ConvTranspose2d, ConvTranspose2dConfig};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, softplus};
use burn::tensor::{Device, Tensor, TensorData};

/// ELU (α = 1) as relu(x) + exp(min(x, 0)) − 1, which never evaluates `exp` of a positive number.
/// burn's `activation::elu` computes exp(x) everywhere and selects with `mask_where`: once a
/// pre-activation passes ~88, exp overflows to inf and the backward pass multiplies the masked-out
/// branch's zero gradient by it, 0·inf = NaN (seen in training:
/// `docs/experiments.md#failures-found-by-measurement`); this form has the same values and gradients
/// and is finite for every finite input. On burn-flex with autodiff it runs as one fused graph node
/// (`fused::elu`, same bits). `simd`: the exponential by `kernels::vmath` (config `simd_math`).
pub fn elu<const D: usize>(x: Tensor<D>, simd: bool) -> Tensor<D> {
    crate::kernels::fused::elu(x, simd)
}

/// Dense layers with ELU between them (Dreamer v1's `act=tf.nn.elu`); the last layer is linear
/// unless `act_last`.
#[derive(Module, Debug)]
pub struct Mlp {
    pub layers: Vec<Linear>,
    pub act_last: bool,
    /// The ELU's exponential by `kernels::vmath` (config `simd_math`).
    pub simd: bool,
}

impl Mlp {
    pub fn new(dims: &[usize], act_last: bool, simd: bool, d: &Device) -> Self {
        let layers = dims
            .windows(2)
            .map(|w| LinearConfig::new(w[0], w[1]).init(d))
            .collect();
        Self {
            layers,
            act_last,
            simd,
        }
    }

    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let n = self.layers.len();
        for (i, l) in self.layers.iter().enumerate() {
            x = l.forward(x);
            if i + 1 < n || self.act_last {
                x = elu(x, self.simd);
            }
        }
        x
    }
}

/// A GRU cell stepped once (burn's `Gru` runs whole sequences). Keras' `GRUCell` with
/// `reset_after=True`, which Dreamer v1 used: r = σ(W_r x + U_r h), z = σ(W_z x + U_z h),
/// n = tanh(W_n x + r ⊙ (U_n h)), h' = z ⊙ h + (1 − z) ⊙ n. Two fused matmuls per step.
#[derive(Module, Debug)]
pub struct GruCell {
    pub input: Linear,
    pub hidden: Linear,
    pub size: usize,
    /// The gates as one fused autodiff node (config `fused_gru`).
    pub fused: bool,
    /// The fused gates' sigmoids and tanh by `kernels::vmath` (config `simd_math`).
    pub simd: bool,
}

impl GruCell {
    pub fn new(d_in: usize, size: usize, fused: bool, simd: bool, d: &Device) -> Self {
        Self {
            input: LinearConfig::new(d_in, 3 * size).init(d),
            hidden: LinearConfig::new(size, 3 * size).init(d),
            size,
            fused,
            simd,
        }
    }

    pub fn forward(&self, x: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let n = self.size;
        let gx = self.input.forward(x);
        let gh = self.hidden.forward(h.clone());
        if self.fused {
            crate::kernels::fused::gru_gates(gx, gh, h, n, self.simd)
        } else {
            crate::kernels::fused::gru_gates_composed(gx, gh, h, n)
        }
    }
}

/// Output side of a conv stack with these layers.
pub fn conv_out_side(mut side: usize, layers: &[ConvLayer]) -> usize {
    for l in layers {
        side = (side - l.kernel) / l.stride + 1;
    }
    side
}

/// Output side of a transposed-conv stack: (in − 1)·s + k + output_padding (padding 0).
pub fn deconv_out_side(mut side: usize, layers: &[ConvLayer]) -> usize {
    for l in layers {
        side = (side - 1) * l.stride + l.kernel + l.out_pad;
    }
    side
}

/// Conv encoder: 4 layers, channels d, 2d, 4d, 8d, ReLU after each, flattened (`docs/dlc.md#networks`).
#[derive(Module, Debug)]
pub struct Encoder {
    pub convs: Vec<Conv2d>,
    /// The convs by `conv_gemm`'s kernels (config `gemm_convs`).
    pub gemm: bool,
    /// The first layer by `conv_gemm` with its stride, not as a space-to-depth conv (config
    /// `direct_convs`; only with `gemm`).
    pub direct: bool,
}

impl Encoder {
    pub fn new(
        depth: usize,
        layers: &[ConvLayer; 4],
        gemm: bool,
        direct: bool,
        d: &Device,
    ) -> Self {
        let ch = [3, depth, 2 * depth, 4 * depth, 8 * depth];
        let convs = (0..4)
            .map(|i| {
                Conv2dConfig::new([ch[i], ch[i + 1]], [layers[i].kernel; 2])
                    .with_stride([layers[i].stride; 2])
                    .init(d)
            })
            .collect();
        Self {
            convs,
            gemm,
            direct: direct && gemm,
        }
    }

    /// [N, 3, S, S] (pixels/255 − 0.5) → [N, embed]. The first layer runs as a space-to-depth conv
    /// (same maths, faster on burn-flex: `crate::kernels::conv`) unless `direct`.
    pub fn forward(&self, mut x: Tensor<4>) -> Tensor<2> {
        for (i, c) in self.convs.iter().enumerate() {
            x = relu(if i == 0 && !self.direct {
                crate::kernels::conv::space_to_depth_conv(c, x, self.gemm)
            } else {
                crate::kernels::conv_gemm::conv_layer(c, x, self.gemm)
            });
        }
        x.flatten(1, 3)
    }
}

/// Observation model: Dense(feat → 32d) → 1×1×32d → 4 transposed convs (ReLU between, none at the end).
/// The output is the mean of a unit-variance Gaussian over pixels (`docs/dlc.md#networks`).
#[derive(Module, Debug)]
pub struct Decoder {
    pub fc: Linear,
    pub deconvs: Vec<ConvTranspose2d>,
    pub width: usize,
    /// The convs by `conv_gemm`'s kernels (config `gemm_convs`).
    pub gemm: bool,
    /// The last layer by `conv_gemm` with its stride, not as a sub-pixel conv (config
    /// `direct_convs`; only with `gemm`).
    pub direct: bool,
}

impl Decoder {
    pub fn new(
        feat: usize,
        depth: usize,
        layers: &[ConvLayer; 4],
        gemm: bool,
        direct: bool,
        d: &Device,
    ) -> Self {
        let width = 32 * depth;
        let ch = [width, 4 * depth, 2 * depth, depth, 3];
        let deconvs = (0..4)
            .map(|i| {
                ConvTranspose2dConfig::new([ch[i], ch[i + 1]], [layers[i].kernel; 2])
                    .with_stride([layers[i].stride; 2])
                    .with_padding_out([layers[i].out_pad; 2])
                    .init(d)
            })
            .collect();
        Self {
            fc: LinearConfig::new(feat, width).init(d),
            deconvs,
            width,
            gemm,
            direct: direct && gemm,
        }
    }

    /// [N, feat] → [N, 3, S, S]. The last layer runs as a sub-pixel conv (same maths, faster on
    /// burn-flex: `crate::kernels::conv`) unless `direct`.
    pub fn forward(&self, feat: Tensor<2>) -> Tensor<4> {
        let n = feat.dims()[0];
        let mut y: Tensor<4> = self.fc.forward(feat).reshape([n, self.width, 1, 1]);
        let last = self.deconvs.len() - 1;
        for (i, dc) in self.deconvs.iter().enumerate() {
            if i < last || self.direct {
                let z = crate::kernels::conv_gemm::deconv_layer(dc, y, self.gemm);
                y = if i < last { relu(z) } else { z };
            } else {
                y = crate::kernels::conv::subpixel_deconv(dc, y, self.gemm);
            }
        }
        y
    }
}

/// Splits [N, 2k] into (mean [N, k], std [N, k]) with std = softplus(x) + min_std
/// (`docs/dlc.md#networks`).
pub fn mean_std(x: Tensor<2>, k: usize, min_std: f64) -> (Tensor<2>, Tensor<2>) {
    let m = x.clone().narrow(1, 0, k);
    let s = softplus(x.narrow(1, k, k), 1.0).add_scalar(min_std);
    (m, s)
}

/// Analytic KL(q‖p) between diagonal Gaussians, per dimension (not summed): [N, k].
pub fn kl_diag(qm: Tensor<2>, qs: Tensor<2>, pm: Tensor<2>, ps: Tensor<2>) -> Tensor<2> {
    let vq = qs.clone().powi_scalar(2);
    let vp = ps.clone().powi_scalar(2);
    ps.log() - qs.log() + (vq + (qm - pm).powi_scalar(2)) / vp.mul_scalar(2.0) - 0.5
}

/// Swaps the two agent halves of the last dimension: [N, 2k] → [N, 2k] with halves exchanged.
pub fn swap_halves(x: Tensor<2>) -> Tensor<2> {
    let k = x.dims()[1] / 2;
    Tensor::cat(vec![x.clone().narrow(1, k, k), x.narrow(1, 0, k)], 1)
}

/// A tensor from host data.
pub fn tensor2(data: Vec<f32>, shape: [usize; 2], d: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data, shape), d)
}

pub fn tensor3(data: Vec<f32>, shape: [usize; 3], d: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(data, shape), d)
}

pub fn tensor4(data: Vec<f32>, shape: [usize; 4], d: &Device) -> Tensor<4> {
    Tensor::from_data(TensorData::new(data, shape), d)
}

pub use crate::kernels::to_vec;

pub fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

/// Re-initialises every parameter from a seeded stream, independent of burn's device RNG (so two
/// models built in parallel tests are still reproducible): Glorot-uniform weights (TF's default, which
/// Dreamer v1 used) and zero biases. Fan-in + fan-out of a weight [a, b, k…] is (a + b)·Πk, the same for
/// Linear ([in, out]), Conv2d ([out, in, k, k]) and ConvTranspose2d ([in, out, k, k]).
pub struct GlorotInit<'a> {
    pub rng: &'a mut Rng,
}

impl ModuleMapper for GlorotInit<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, t, mapper) = param.consume();
        let dims = t.dims();
        let n: usize = dims.iter().product();
        let vals: Vec<f32> = if D == 1 {
            vec![0.0; n]
        } else {
            let rf: usize = dims[2..].iter().product();
            let limit = (6.0 / ((dims[0] + dims[1]) * rf) as f64).sqrt();
            (0..n)
                .map(|_| ((self.rng.uniform() * 2.0 - 1.0) * limit) as f32)
                .collect()
        };
        Param::from_mapped_value(id, with_values(&t, vals), mapper)
    }
}

/// A tensor of `t`'s shape and device holding `vals` (which must fit the shape), an autodiff leaf
/// if `t` is one: how initialisation, checkpoints and weights files set a parameter's values.
pub fn with_values<const D: usize>(t: &Tensor<D>, vals: Vec<f32>) -> Tensor<D> {
    let nt: Tensor<D> = Tensor::from_data(TensorData::new(vals, t.dims()), &t.device());
    if t.is_require_grad() {
        nt.require_grad()
    } else {
        nt
    }
}

/// A copy whose parameters are constants: the graph still flows *through* ops that use them (so the
/// actor's gradient passes through the dynamics, `docs/dlc.md#behaviour-learning`) but no gradient is
/// recorded *for* them.
pub struct Freeze;

impl ModuleMapper for Freeze {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, t, mapper) = param.consume();
        Param::from_mapped_value(id, Tensor::from_inner(t.inner()), mapper)
    }
}

pub fn frozen<M: Module>(m: &M) -> M {
    m.clone().map(&mut Freeze)
}

/// Copies every parameter as a new autodiff leaf with the same values, id and `require_grad`: a
/// data-parallel shard's own parameters (`Trainer::gradients`), whose graph shares no node with
/// another shard's, and whose gradients land under the same `ParamId`s.
pub struct FreshLeaves;

impl ModuleMapper for FreshLeaves {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, t, mapper) = param.consume();
        let req = t.is_require_grad();
        let mut nt = t.detach();
        if req {
            nt = nt.require_grad();
        }
        Param::from_mapped_value(id, nt, mapper)
    }
}

pub fn fresh_leaves<M: Module>(m: &M) -> M {
    m.clone().map(&mut FreshLeaves)
}

/// Moves every parameter off the autodiff backend, onto the inner one (the same kernels).
pub struct WithoutAutodiff;

impl ModuleMapper for WithoutAutodiff {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, t, mapper) = param.consume();
        Param::from_mapped_value(id, t.without_autodiff(), mapper)
    }
}

/// A copy for inference only (acting). Why not [`frozen`]: the autodiff backend registers every op
/// of an autodiff tensor with its graph server, tracked or not, and frees those records only when a
/// backward pass runs. A process that only races (tournaments, evaluations) never runs one, so frozen
/// autodiff copies leak memory there (`docs/experiments.md#failures-found-by-measurement`).
pub fn inference<M: Module>(m: &M) -> M {
    m.clone().map(&mut WithoutAutodiff)
}

/// Every float parameter's values, in visit order (used by checkpoints and tests).
#[derive(Default)]
pub struct ReadParams {
    pub tensors: Vec<(Vec<usize>, Vec<f32>)>,
}

impl ModuleVisitor for ReadParams {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let t = p.val();
        self.tensors.push((t.dims().to_vec(), to_vec(t)));
    }
}

pub fn read_params<M: Module>(m: &M) -> Vec<(Vec<usize>, Vec<f32>)> {
    let mut v = ReadParams::default();
    m.visit(&mut v);
    v.tensors
}

/// Replaces every float parameter's values, in visit order; the shapes must match (checked).
pub struct WriteParams {
    pub tensors: std::vec::IntoIter<(Vec<usize>, Vec<f32>)>,
    pub error: Option<String>,
    pub index: usize,
}

impl ModuleMapper for WriteParams {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let i = self.index;
        self.index += 1;
        let Some((shape, vals)) = self.tensors.next() else {
            self.error
                .get_or_insert(format!("parameter {i}: missing from the file"));
            return param;
        };
        let (id, t, mapper) = param.consume();
        let dims = t.dims();
        if shape != dims.to_vec() || vals.len() != dims.iter().product::<usize>() {
            self.error.get_or_insert(format!(
                "parameter {i}: shape {shape:?} in the file, {dims:?} in the model"
            ));
            return Param::from_mapped_value(id, t, mapper);
        }
        Param::from_mapped_value(id, with_values(&t, vals), mapper)
    }
}

pub fn write_params<M: Module>(m: M, tensors: Vec<(Vec<usize>, Vec<f32>)>) -> Result<M, String> {
    let n = tensors.len();
    let mut w = WriteParams {
        tensors: tensors.into_iter(),
        error: None,
        index: 0,
    };
    let m = m.map(&mut w);
    if let Some(e) = w.error {
        return Err(e);
    }
    if w.index != n {
        return Err(format!(
            "{n} parameters in the file, {} in the model",
            w.index
        ));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `direct_convs`: the encoder's first and the decoder's last layer by `conv_gemm` with their
    /// strides give the rearranged layers' outputs and gradients to float rounding.
    #[test]
    fn direct_image_layers_equal_the_rearranged_ones() {
        use burn::tensor::Distribution;
        let d = crate::default_device();
        let rel = |a: Vec<f32>, b: Vec<f32>| -> f32 {
            let num: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
            (num / b.iter().map(|y| y * y).sum::<f32>()).sqrt()
        };
        for size in [32, 96] {
            let (enc, dec) = crate::config::conv_geometry(size).unwrap();
            let mut rng = Rng::new(1);
            let e0 = Encoder::new(4, &enc, true, false, &d).map(&mut GlorotInit { rng: &mut rng });
            let e1 = Encoder {
                direct: true,
                ..e0.clone()
            };
            let x: Tensor<4> =
                Tensor::random([3, 3, size, size], Distribution::Uniform(-0.5, 0.5), &d);
            let run = |e: &Encoder| {
                let y = e.forward(x.clone());
                let g = (y.clone() * y.clone()).sum().backward();
                let gw = to_vec(e.convs[0].weight.val().grad(&g).expect("a gradient"));
                (to_vec(y), gw)
            };
            let ((y0, g0), (y1, g1)) = (run(&e0), run(&e1));
            assert!(
                rel(y1, y0) < 1e-5 && rel(g1, g0) < 1e-5,
                "encoder at {size}"
            );
            let d0 =
                Decoder::new(20, 4, &dec, true, false, &d).map(&mut GlorotInit { rng: &mut rng });
            let d1 = Decoder {
                direct: true,
                ..d0.clone()
            };
            let f: Tensor<2> = Tensor::random([3, 20], Distribution::Normal(0.0, 1.0), &d);
            let run = |m: &Decoder| {
                let y = m.forward(f.clone());
                let g = (y.clone() * y.clone()).sum().backward();
                let gw = to_vec(m.deconvs[3].weight.val().grad(&g).expect("a gradient"));
                (to_vec(y.flatten::<2>(1, 3)), gw)
            };
            let ((y0, g0), (y1, g1)) = (run(&d0), run(&d1));
            assert!(
                rel(y1, y0) < 1e-5 && rel(g1, g0) < 1e-5,
                "decoder at {size}"
            );
        }
    }

    /// Same values and gradients as ELU, and finite where burn's `elu` backward gives NaN.
    #[test]
    fn elu_is_finite_for_large_inputs() {
        let d = crate::default_device();
        let xs = [-100.0f32, -1.0, -0.25, 0.5, 3.0, 100.0, 1000.0];
        let x = Tensor::<1>::from_data(TensorData::new(xs.to_vec(), [xs.len()]), &d).require_grad();
        let y = elu(x.clone(), false);
        let grads = y.clone().sum().backward();
        let g: Vec<f32> = x.grad(&grads).unwrap().into_data().try_to_vec().unwrap();
        let y: Vec<f32> = y.into_data().try_to_vec().unwrap();
        for (i, &v) in xs.iter().enumerate() {
            let (want, dwant) = if v > 0.0 {
                (v, 1.0)
            } else {
                (v.exp() - 1.0, v.exp())
            };
            assert!((y[i] - want).abs() < 1e-6, "elu({v}) = {} ≠ {want}", y[i]);
            assert!(
                (g[i] - dwant).abs() < 1e-6,
                "elu'({v}) = {} ≠ {dwant}",
                g[i]
            );
        }
    }
}
