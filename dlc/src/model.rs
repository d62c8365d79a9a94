//! The three parameter groups (`docs/dlc.md#networks`, `docs/dlc.md#behaviour-learning`): the world
//! model (encoder, observer head for `dlc`, RSSM, decoder, reward), the value model and the action
//! model. Each group is one burn `Module` with its own Adam, so "three optimizers with disjoint
//! parameters" holds by construction.

use crate::config::{DlcConfig, Method, conv_geometry};
use crate::nets::{Decoder, Encoder, GlorotInit, Mlp};
use crate::rng::{Purpose, Rng};
use crate::rssm::{ACT, Rssm};
use burn::module::Module;
use burn::tensor::activation::{softplus, tanh};
use burn::tensor::{Device, Tensor};

#[derive(Module, Debug)]
pub struct WorldModel {
    /// Ego embedding z^i from the agent's own image.
    pub encoder: Encoder,
    /// `dlc` only: a second conv stack on the ego image giving the predicted opponent embedding z̃^¬i.
    pub observer: Option<Encoder>,
    pub rssm: Rssm,
    /// Per-agent observation model (shared by the two agents).
    pub decoder: Decoder,
    /// Per-agent reward model: Dense 230→400 ELU, 400→400 ELU, 400→1.
    pub reward: Mlp,
}

impl WorldModel {
    pub fn new(c: &DlcConfig, d: &Device) -> Self {
        let (enc, dec) = conv_geometry(c.image_size).expect("validated image size");
        let f = c.feat_size();
        Self {
            encoder: Encoder::new(c.cnn_depth, &enc, c.gemm_convs, c.direct_convs, d),
            observer: (c.method == Method::Dlc)
                .then(|| Encoder::new(c.cnn_depth, &enc, c.gemm_convs, c.direct_convs, d)),
            rssm: Rssm::new(
                c.method.cell_agents(),
                c.deter,
                c.stoch,
                c.rssm_hidden,
                c.embed_size(),
                c.min_std,
                c.symmetrize,
                c.fused_gru,
                c.simd_math,
                d,
            ),
            decoder: Decoder::new(f, c.cnn_depth, &dec, c.gemm_convs, c.direct_convs, d),
            reward: Mlp::new(&[f, c.head_units, c.head_units, 1], false, c.simd_math, d),
        }
    }
}

/// Value model: Dense 230→400 ELU, two more 400→400 ELU, 400→1.
#[derive(Module, Debug)]
pub struct ValueModel {
    pub mlp: Mlp,
}

impl ValueModel {
    pub fn new(c: &DlcConfig, d: &Device) -> Self {
        let u = c.head_units;
        Self {
            mlp: Mlp::new(&[c.feat_size(), u, u, u, 1], false, c.simd_math, d),
        }
    }

    /// [N, F] → [N].
    pub fn forward(&self, f: Tensor<2>) -> Tensor<1> {
        let n = f.dims()[0];
        self.mlp.forward(f).reshape([n])
    }
}

/// Action model: Dense 230→400 ELU, three more 400→400 ELU, 400→(mean 3, std 3); Dreamer's tanh-normal.
#[derive(Module, Debug)]
pub struct ActorModel {
    pub mlp: Mlp,
    pub mean_scale: f64,
    /// softplus⁻¹(init_std), added before the softplus so the initial std is `init_std`.
    pub raw_init_std: f64,
    pub min_std: f64,
}

impl ActorModel {
    pub fn new(c: &DlcConfig, d: &Device) -> Self {
        let u = c.head_units;
        Self {
            mlp: Mlp::new(&[c.feat_size(), u, u, u, u, 2 * ACT], false, c.simd_math, d),
            mean_scale: c.action_mean_scale,
            raw_init_std: (c.action_init_std.exp() - 1.0).ln(),
            min_std: c.action_min_std,
        }
    }

    /// Pre-tanh Gaussian: mean = s·tanh(m/s), std = softplus(x + softplus⁻¹(init)) + min.
    pub fn dist(&self, f: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let (m, s, _) = self.dist_raw(f);
        (m, s)
    }

    /// [`Self::dist`] and the raw mean output over the scale, m/s: the mean saturates where |m/s|
    /// passes about 2 (the input of the config's `action_mean_reg` penalty).
    pub fn dist_raw(&self, f: Tensor<2>) -> (Tensor<2>, Tensor<2>, Tensor<2>) {
        let x = self.mlp.forward(f);
        let raw = x.clone().narrow(1, 0, ACT).div_scalar(self.mean_scale);
        let m = tanh(raw.clone()).mul_scalar(self.mean_scale);
        let s = softplus(x.narrow(1, ACT, ACT).add_scalar(self.raw_init_std), 1.0)
            .add_scalar(self.min_std);
        (m, s, raw)
    }

    /// Reparameterised sample tanh(mean + std·eps), in [−1, 1]³.
    pub fn sample(&self, f: Tensor<2>, eps: Tensor<2>) -> Tensor<2> {
        self.sample_raw(f, eps).0
    }

    /// [`Self::sample`] and m/s (see [`Self::dist_raw`]).
    pub fn sample_raw(&self, f: Tensor<2>, eps: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let (m, s, raw) = self.dist_raw(f);
        (tanh(m + s * eps), raw)
    }

    /// [`Self::sample_raw`] and a one-sample estimate of the policy's entropy per row, −log π(a|s)
    /// of the tanh-squashed Gaussian (Dreamer v2's estimator): Σ log σ + ½ε² + ½ log 2π +
    /// log(1 − tanh²u) over the action's dimensions, with u = μ + σε. The last term is about −2|u|
    /// where the tanh saturates, so an entropy bonus keeps pulling a saturated mean back where the
    /// world model's gradient reaches it, with a gradient that does not vanish there (the input of
    /// the config's `actor_entropy`). [rows, 1].
    pub fn sample_entropy(
        &self,
        f: Tensor<2>,
        eps: Tensor<2>,
    ) -> (Tensor<2>, Tensor<2>, Tensor<2>) {
        let (m, s, raw) = self.dist_raw(f);
        let u = m + s.clone() * eps.clone();
        // log(1 − tanh²u) = 2·(log 2 − u − softplus(−2u)), finite for every u.
        let log_det = (u.clone().neg().add_scalar(std::f64::consts::LN_2)
            - softplus(u.clone().mul_scalar(-2.0), 1.0))
        .mul_scalar(2.0);
        let half_log_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
        let ent = (s.log() + eps.powi_scalar(2).mul_scalar(0.5).add_scalar(half_log_2pi) + log_det)
            .sum_dim(1);
        (tanh(u), raw, ent)
    }

    /// The mode used in evaluation **[choice]**: tanh(mean). Dreamer v1 picks the most likely of 100
    /// samples; tanh of the pre-tanh mean is the common deterministic stand-in and costs one pass.
    pub fn mode(&self, f: Tensor<2>) -> Tensor<2> {
        tanh(self.dist(f).0)
    }
}

/// All parameters of one learner.
#[derive(Clone, Debug)]
pub struct Nets {
    pub world: WorldModel,
    pub value: ValueModel,
    pub actor: ActorModel,
}

impl Nets {
    /// Builds and initialises from the seed plan's `Init` stream: the weights depend only on the config.
    pub fn new(c: &DlcConfig, d: &Device) -> Self {
        let mut rng = Rng::derived(c.seed, Purpose::Init, 0);
        let world = WorldModel::new(c, d).map(&mut GlorotInit { rng: &mut rng });
        let value = ValueModel::new(c, d).map(&mut GlorotInit { rng: &mut rng });
        let actor = ActorModel::new(c, d).map(&mut GlorotInit { rng: &mut rng });
        Self {
            world,
            value,
            actor,
        }
    }

    pub fn num_params(&self) -> usize {
        self.world.num_params() + self.value.num_params() + self.actor.num_params()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    /// The entropy estimate equals −log π(a|s) of the tanh-squashed Gaussian, computed here in f64
    /// from the distribution's own mean and std, and stays finite where the tanh saturates.
    #[test]
    fn entropy_estimate_is_the_squashed_gaussians_negative_log_density() {
        let c = DlcConfig::smoke(Method::Individual, 3);
        let d = crate::default_device();
        let actor = Nets::new(&c, &d).actor;
        for scale in [1.0, 300.0] {
            let f: Tensor<2> =
                Tensor::random([5, c.feat_size()], Distribution::Normal(0.0, scale), &d);
            let eps: Tensor<2> = Tensor::random([5, ACT], Distribution::Normal(0.0, 1.0), &d);
            let (m, s) = actor.dist(f.clone());
            let (a, _, ent) = actor.sample_entropy(f, eps.clone());
            let vals = crate::nets::to_vec::<2>;
            let (m, s, e, a, ent) = (vals(m), vals(s), vals(eps), vals(a), vals(ent));
            assert_eq!(ent.len(), 5);
            for r in 0..5 {
                let mut want = 0.0f64;
                for j in 0..ACT {
                    let k = r * ACT + j;
                    let (m, s, e) = (m[k] as f64, s[k] as f64, e[k] as f64);
                    let u = m + s * e;
                    assert!((a[k] as f64 - u.tanh()).abs() < 1e-5);
                    // log(1 − tanh²u) = log 4 − 2|u| − 2·log(1 + e^{−2|u|}).
                    let log_det = 4f64.ln() - 2.0 * u.abs() - 2.0 * (-2.0 * u.abs()).exp().ln_1p();
                    want +=
                        s.ln() + 0.5 * e * e + 0.5 * (2.0 * std::f64::consts::PI).ln() + log_det;
                }
                let got = ent[r] as f64;
                assert!(got.is_finite(), "scale {scale}: entropy {got}");
                assert!(
                    (got - want).abs() < 1e-3 * want.abs().max(1.0),
                    "scale {scale}: {got} vs {want}"
                );
            }
        }
    }
}
