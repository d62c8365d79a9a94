//! Adam with global-norm gradient clipping, one instance per parameter group
//! (`docs/dlc.md#behaviour-learning`).
//!
//! Written here rather than using burn's `Adam` for two reasons: burn's clipping is per tensor (the paper
//! clips the global norm to 100), and the moment estimates must go into our checkpoints exactly; keyed
//! by parameter *visit order* they survive a rebuild of the module (burn keys them by random `ParamId`s).
//! The update is TF/Keras' Adam, as Dreamer v1 used: lr_t = lr·√(1−β₂ᵗ)/(1−β₁ᵗ),
//! p ← p − lr_t·m/(√v + ε).

use crate::nets::to_vec;
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Tensor, TensorData};

/// First and second moments of one parameter, flattened. Host copies after a checkpoint load; they
/// move to the device at the first step.
// The host variant exists only between loading a checkpoint and the first step.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
enum Moments {
    Host(Vec<f32>, Vec<f32>),
    Device(Tensor<1>, Tensor<1>),
}

#[derive(Clone, Debug)]
pub struct Adam {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    pub clip: f64,
    /// Steps taken.
    pub t: u64,
    moments: Vec<Option<Moments>>,
}

/// Saved form of an optimizer: step count and per-parameter moments (None = never updated).
#[derive(Clone, Debug, PartialEq)]
pub struct AdamState {
    pub t: u64,
    pub moments: Vec<Option<(Vec<f32>, Vec<f32>)>>,
}

struct SqNorm<'a> {
    g: &'a GradientsParams,
    acc: Vec<Tensor<1>>,
}

impl ModuleVisitor for SqNorm<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.g.get::<D>(p.id) {
            self.acc.push(g.powi_scalar(2).sum());
        }
    }
}

/// Global L2 norm of a group's gradients (√ of the sum of all squared entries).
pub fn global_norm<M: Module>(m: &M, g: &GradientsParams) -> f64 {
    let mut v = SqNorm { g, acc: vec![] };
    m.visit(&mut v);
    if v.acc.is_empty() {
        return 0.0;
    }
    (Tensor::cat(v.acc, 0).sum().into_scalar::<f32>() as f64).sqrt()
}

struct AddGrads<'a> {
    into: &'a mut GradientsParams,
    from: GradientsParams,
}

impl ModuleVisitor for AddGrads<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.from.remove::<D>(p.id) {
            let sum = match self.into.remove::<D>(p.id) {
                Some(acc) => acc + g,
                None => g,
            };
            self.into.register::<D>(p.id, sum);
        }
    }
}

/// Adds `from`'s gradient of every parameter of `m` to `into`'s (a data-parallel step's shards).
pub fn add_grads<M: Module>(m: &M, into: &mut GradientsParams, from: GradientsParams) {
    m.visit(&mut AddGrads { into, from });
}

struct Step<'a> {
    opt: &'a mut Adam,
    grads: &'a mut GradientsParams,
    scale: f64,
    lr_t: f64,
    index: usize,
}

impl ModuleMapper for Step<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let i = self.index;
        self.index += 1;
        if self.opt.moments.len() <= i {
            self.opt.moments.resize(i + 1, None);
        }
        let (id, t, mapper) = param.consume();
        let Some(g) = self.grads.remove::<D>(id) else {
            return Param::from_mapped_value(id, t, mapper);
        };
        let dims = t.dims();
        let n: usize = dims.iter().product();
        let g: Tensor<1> = g.reshape([n]).mul_scalar(self.scale);
        let (b1, b2) = (self.opt.beta1, self.opt.beta2);
        let (m, v) = match self.opt.moments[i].take() {
            Some(Moments::Device(m, v)) => (m, v),
            Some(Moments::Host(m, v)) => (
                Tensor::from_data(TensorData::new(m, [n]), &g.device()),
                Tensor::from_data(TensorData::new(v, [n]), &g.device()),
            ),
            None => (g.zeros_like(), g.zeros_like()),
        };
        let m = m.mul_scalar(b1) + g.clone().mul_scalar(1.0 - b1);
        let v = v.mul_scalar(b2) + g.powi_scalar(2).mul_scalar(1.0 - b2);
        let delta = (m.clone() / v.clone().sqrt().add_scalar(self.opt.eps)).mul_scalar(self.lr_t);
        self.opt.moments[i] = Some(Moments::Device(m, v));
        let req = t.is_require_grad();
        let mut nt = Tensor::from_inner(t.inner() - delta.reshape(dims));
        if req {
            nt = nt.require_grad();
        }
        Param::from_mapped_value(id, nt, mapper)
    }
}

impl Adam {
    pub fn new(lr: f64, eps: f64, clip: f64) -> Self {
        Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps,
            clip,
            t: 0,
            moments: vec![],
        }
    }

    /// Clips `grads` to global norm `clip` (TF's clip_by_global_norm: g·clip/max(norm, clip)) and takes
    /// one Adam step on every parameter of `m` that has a gradient. Returns the pre-clip norm.
    pub fn step<M: Module>(&mut self, m: M, mut grads: GradientsParams) -> (M, f64) {
        let norm = global_norm(&m, &grads);
        let scale = if norm.is_finite() && norm > self.clip {
            self.clip / norm
        } else {
            1.0
        };
        self.t += 1;
        let t = self.t as i32;
        let lr_t = self.lr * (1.0 - self.beta2.powi(t)).sqrt() / (1.0 - self.beta1.powi(t));
        let mut s = Step {
            opt: self,
            grads: &mut grads,
            scale,
            lr_t,
            index: 0,
        };
        let m = m.map(&mut s);
        (m, norm)
    }

    pub fn state(&self) -> AdamState {
        AdamState {
            t: self.t,
            moments: self
                .moments
                .iter()
                .map(|x| match x {
                    None => None,
                    Some(Moments::Host(m, v)) => Some((m.clone(), v.clone())),
                    Some(Moments::Device(m, v)) => Some((to_vec(m.clone()), to_vec(v.clone()))),
                })
                .collect(),
        }
    }

    pub fn load_state(&mut self, s: AdamState) {
        self.t = s.t;
        self.moments = s
            .moments
            .into_iter()
            .map(|x| x.map(|(m, v)| Moments::Host(m, v)))
            .collect();
    }
}
