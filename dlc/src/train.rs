//! One train step's objective (`docs/dlc.md#representation-learning`,
//! `docs/dlc.md#behaviour-learning`): representation learning on a replay batch, then behaviour
//! learning by imagined self-play from every posterior state, for three Adam optimizers (the step
//! itself, its gradients and their updates, is `shards.rs`).
//!
//! One forward pass builds all three losses and one backward pass computes every gradient. The groups
//! stay disjoint because imagination runs through *frozen* copies of the RSSM, reward and value models
//! (constants in the graph: gradients flow through them into the actions, never into them), the start
//! states are detached, and the value loss sees detached features. So the world model's gradient is
//! exactly ∇ model loss, the actor's is ∇ actor loss through the learned dynamics (analytic value
//! gradients), and the value model's is ∇ value loss, as in Dreamer v1's three gradient tapes.

use crate::config::{DlcConfig, Method};
use crate::model::{ActorModel, Nets, ValueModel, WorldModel};
use crate::nets::{frozen, tensor3, tensor4};
use crate::optim::Adam;
use crate::replay::Batch;
use crate::rng::Rng;
use crate::rssm::{ACT, State};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

/// The losses train.csv reports: one train step's, or a race's mean over its steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Losses {
    /// Total world-model loss (weighted over embedding combinations).
    pub model_loss: f64,
    /// ½·Σ pixel squared error per image, summed over the two agents; weighted mean over combinations.
    pub image_loss: f64,
    /// ½·(r − r̂)², summed over agents; weighted mean over combinations.
    pub reward_loss: f64,
    /// KL(post‖prior) before free nats (joint: over the 60 joint dims; individual: summed per agent).
    pub kl: f64,
    /// `dlc` only: image loss of the combinations with a predicted opponent embedding (else 0).
    pub image_loss_pred: f64,
    pub actor_loss: f64,
    pub value_loss: f64,
    /// Mean imagined reward per agent step (diagnostic).
    pub imag_reward: f64,
}

impl Losses {
    /// The fields' names, which are train.csv's column names, in its order.
    pub const NAMES: [&'static str; 8] = [
        "model_loss",
        "image_loss",
        "reward_loss",
        "kl",
        "image_loss_pred",
        "actor_loss",
        "value_loss",
        "imag_reward",
    ];

    /// The fields in [`Self::NAMES`]' order.
    pub fn values(&self) -> [f64; 8] {
        [
            self.model_loss,
            self.image_loss,
            self.reward_loss,
            self.kl,
            self.image_loss_pred,
            self.actor_loss,
            self.value_loss,
            self.imag_reward,
        ]
    }

    fn from_values(v: [f64; 8]) -> Self {
        let [
            model_loss,
            image_loss,
            reward_loss,
            kl,
            image_loss_pred,
            actor_loss,
            value_loss,
            imag_reward,
        ] = v;
        Self {
            model_loss,
            image_loss,
            reward_loss,
            kl,
            image_loss_pred,
            actor_loss,
            value_loss,
            imag_reward,
        }
    }

    /// Each field's mean over `all`, summed in `all`'s order as x₁/n + x₂/n + ….
    pub fn mean<'a>(all: impl ExactSizeIterator<Item = &'a Losses>) -> Self {
        let n = all.len().max(1) as f64;
        let mut sum = [0.0; 8];
        for x in all {
            for (s, v) in sum.iter_mut().zip(x.values()) {
                *s += v / n;
            }
        }
        Self::from_values(sum)
    }
}

/// Scalars of one train step: its losses and the three optimizers' gradient norms.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    #[serde(flatten)]
    pub losses: Losses,
    pub model_grad_norm: f64,
    pub actor_grad_norm: f64,
    pub value_grad_norm: f64,
}

/// The learner: parameters, optimizers, counters.
#[derive(Clone, Debug)]
pub struct Trainer {
    pub cfg: DlcConfig,
    pub device: Device,
    pub nets: Nets,
    pub opt_model: Adam,
    pub opt_value: Adam,
    pub opt_actor: Adam,
    pub steps: u64,
    /// The slow copy of the value model that the λ-returns bootstrap from (config
    /// `value_target_every`; `None` when off: the live value model is used). Constants, no graph.
    pub value_target: Option<ValueModel>,
}

/// The standard normals one train step's pass over a batch of `b` sequences consumes, drawn in this
/// order: the posterior samples of the filter ([L, M, n·stoch]), then imagination's state samples
/// ([H, cells, n·stoch]) and action samples ([H, n·cells, 3]: one row per agent). An explicit value
/// so that an outside implementation of the step can be fed the same draws (`harness step-case`,
/// `docs/dlc.md#checking-the-train-step`).
#[derive(Clone, Debug, PartialEq)]
pub struct StepNoise {
    pub posterior: Vec<f32>,
    pub state: Vec<f32>,
    pub action: Vec<f32>,
}

impl StepNoise {
    /// The draws of a pass over `b` sequences under `cfg`, taken from `rng` in the order above.
    pub fn draw(cfg: &DlcConfig, b: usize, rng: &mut Rng) -> Self {
        let (l, h) = (cfg.seq_len, cfg.horizon);
        let n = cfg.method.cell_agents();
        let ks = n * cfg.stoch;
        // Filter cells: one per (combination, sequence) for the joint cell, one per (agent,
        // sequence) for `individual`; imagination starts from combination (z¹, z²) only.
        let combos = if cfg.method == Method::Dlc { 3 } else { 1 };
        let m = if n == 2 { combos * b } else { 2 * b };
        let cells = l * if n == 2 { b } else { 2 * b };
        let posterior = rng.normals(l * m * ks);
        let state = rng.normals(h * cells * ks);
        let action = rng.normals(h * cells * n * ACT);
        Self {
            posterior,
            state,
            action,
        }
    }
}

/// Everything the behaviour losses produce (exposed for the gradient tests).
pub struct Behaviour {
    pub actor_loss: Tensor<1>,
    pub value_loss: Tensor<1>,
    pub imag_reward: Tensor<1>,
}

/// The world-model forward pass over a batch.
pub struct Representation {
    pub model_loss: Tensor<1>,
    pub image_loss: Tensor<1>,
    pub reward_loss: Tensor<1>,
    pub kl: Tensor<1>,
    pub image_loss_pred: Option<Tensor<1>>,
    /// Posterior states that start imagination (combination (z¹, z²) only), not yet detached.
    pub starts: State,
    /// The parts of `model_loss`, for a sharded step whose free-nats clamp is decided on the whole
    /// batch: image and reward loss per combination, KL per group before free nats (combinations for
    /// the joint cell, the two agents for `individual`).
    pub recs: Vec<Tensor<1>>,
    pub rews: Vec<Tensor<1>>,
    pub kl_groups: Tensor<1>,
}

fn mean_all<const D: usize>(x: Tensor<D>) -> Tensor<1> {
    x.mean()
}

impl Trainer {
    pub fn new(cfg: DlcConfig, device: Device) -> Self {
        cfg.validate().expect("valid config");
        let nets = Nets::new(&cfg, &device);
        let opt_model = Adam::new(cfg.model_lr, cfg.adam_eps, cfg.grad_clip);
        let opt_value = Adam::new(cfg.value_lr, cfg.adam_eps, cfg.grad_clip);
        let opt_actor = Adam::new(cfg.actor_lr, cfg.adam_eps, cfg.grad_clip);
        let mut tr = Self {
            cfg,
            device,
            nets,
            opt_model,
            opt_value,
            opt_actor,
            steps: 0,
            value_target: None,
        };
        tr.refresh_value_target();
        tr
    }

    /// Sets the slow value copy to the live value model's weights (config `value_target_every`;
    /// nothing when it is 0). Called at every step that is a multiple of the period, and after a
    /// checkpoint's weights are loaded (checkpoints fall on such steps: `DlcConfig::validate`).
    pub fn refresh_value_target(&mut self) {
        self.value_target = (self.cfg.value_target_every > 0).then(|| frozen(&self.nets.value));
    }

    /// Embedding combinations filtered for this method (`docs/dlc.md#representation-learning`) and
    /// their weights.
    pub fn combos(&self) -> Vec<f64> {
        match self.cfg.method {
            Method::Dlc => self.cfg.combo_weights.to_vec(),
            Method::Joint | Method::Individual => vec![1.0],
        }
    }

    /// Representation loss (paper Eq. 2) with the 2:1:1 weighting and free nats.
    pub fn representation(
        &self,
        world: &WorldModel,
        batch: &Batch,
        noise: &StepNoise,
    ) -> Representation {
        let c = &self.cfg;
        let d = &self.device;
        let (b, l, s) = (batch.b, batch.l, batch.size);
        let rssm = &world.rssm;
        let n = rssm.agents;
        let x = 3 * s * s;
        let imgs = tensor4(batch.images.clone(), [2 * l * b, 3, s, s], d);
        let emb = world.encoder.forward(imgs.clone());
        let e = emb.dims()[1];
        let agent = |t: &Tensor<2>, i: usize| -> Tensor<3> {
            t.clone().narrow(0, i * l * b, l * b).reshape([l, b, e])
        };
        let (e1, e2) = (agent(&emb, 0), agent(&emb, 1));
        let acts: Tensor<3> = tensor3(batch.actions.clone(), [l, b, 2 * ACT], d);
        let weights = self.combos();
        let nc = weights.len();
        // Cell inputs [L, M, n·k]; rows m = combo·B + b (joint) or agent·B + b (individual).
        let (cell_emb, cell_act): (Tensor<3>, Tensor<3>) = match c.method {
            Method::Individual => {
                let a: Tensor<4> = acts.reshape([l, b, 2, ACT]).swap_dims(1, 2);
                (Tensor::cat(vec![e1, e2], 1), a.reshape([l, 2 * b, ACT]))
            }
            Method::Joint => (Tensor::cat(vec![e1, e2], 2), acts),
            Method::Dlc => {
                let obs = world.observer.as_ref().expect("dlc has an observer");
                let pred = obs.forward(imgs.clone());
                // The observer on car 1's image predicts car 2's embedding, and vice versa.
                let (p2, p1) = (agent(&pred, 0), agent(&pred, 1));
                let first = Tensor::cat(vec![e1.clone(), e1, p1], 1);
                let second = Tensor::cat(vec![e2.clone(), p2, e2], 1);
                (
                    Tensor::cat(vec![first, second], 2),
                    Tensor::cat(vec![acts.clone(), acts.clone(), acts], 1),
                )
            }
        };
        let m = cell_emb.dims()[1];
        let ks = n * c.stoch;
        assert_eq!(
            noise.posterior.len(),
            l * m * ks,
            "posterior noise for this batch"
        );
        let eps = tensor3(noise.posterior.clone(), [l, m, ks], d);
        let mut state = rssm.initial(m, d);
        let (mut posts, mut pms, mut pss) = (vec![], vec![], vec![]);
        for t in 0..l {
            let a_t: Tensor<2> = cell_act.clone().narrow(0, t, 1).reshape([m, n * ACT]);
            let e_t: Tensor<2> = cell_emb.clone().narrow(0, t, 1).reshape([m, n * e]);
            let eps_t: Tensor<2> = eps.clone().narrow(0, t, 1).reshape([m, ks]);
            let (post_t, pm, ps) = rssm.observe_step(&state, a_t, e_t, eps_t);
            posts.push(post_t.clone());
            pms.push(pm);
            pss.push(ps);
            state = post_t;
        }
        let post = State::cat(posts);
        let prior_mean = Tensor::cat(pms, 0);
        let prior_std = Tensor::cat(pss, 0);
        let kl_rows =
            crate::nets::kl_diag(post.mean.clone(), post.std.clone(), prior_mean, prior_std)
                .sum_dim(1); // [L·M, 1]
        // Groups for KL: combos (joint) or agents (individual), each averaged over time and batch.
        let g = if n == 2 { nc } else { 2 };
        let kl_g: Tensor<1> = kl_rows
            .reshape([l, g, b])
            .mean_dim(2)
            .mean_dim(0)
            .reshape([g]);
        let kl_free = kl_g.clone().clamp_min(c.free_nats);

        let feats = rssm.agent_feats(&post);
        let rows = feats.dims()[0];
        let dec: Tensor<2> = world.decoder.forward(feats.clone()).reshape([rows, x]);
        let rew: Tensor<1> = world.reward.forward(feats).reshape([rows]);
        let tgt_img: Tensor<3> = imgs.reshape([2, l * b, x]);
        let tgt_rew: Tensor<2> = Tensor::<2>::from_data(
            burn::tensor::TensorData::new(batch.rewards.clone(), [2, l * b]),
            d,
        );
        let (recs, rews) = reconstruction_losses(dec, rew, tgt_img, tgt_rew, n, nc, [l, b, x]);
        let (model_loss, image_loss, reward_loss, kl) =
            self.weighted_losses(&weights, &recs, &rews, &kl_g, kl_free, n);
        let image_loss_pred =
            (nc == 3).then(|| (recs[1].clone() + recs[2].clone()).mul_scalar(0.5));
        // Imagination starts from every posterior state of combination (z¹, z²): rows (t, combo, b).
        let starts = if n == 2 && nc > 1 {
            let pick = |t: Tensor<2>| -> Tensor<2> {
                let k = t.dims()[1];
                t.reshape([l, nc, b, k]).narrow(1, 0, 1).reshape([l * b, k])
            };
            State {
                deter: pick(post.deter),
                stoch: pick(post.stoch),
                mean: pick(post.mean),
                std: pick(post.std),
            }
        } else {
            post
        };
        Representation {
            model_loss,
            image_loss,
            reward_loss,
            kl,
            image_loss_pred,
            starts,
            recs,
            rews,
            kl_groups: kl_g,
        }
    }

    /// The model loss and the logged image, reward and KL losses: combination `ci`'s terms
    /// weighted by `weights[ci]` (the logged ones by their share), or the one group's as they are.
    fn weighted_losses(
        &self,
        weights: &[f64],
        recs: &[Tensor<1>],
        rews: &[Tensor<1>],
        kl_g: &Tensor<1>,
        kl_free: Tensor<1>,
        n: usize,
    ) -> (Tensor<1>, Tensor<1>, Tensor<1>, Tensor<1>) {
        let (c, d) = (&self.cfg, &self.device);
        let nc = weights.len();
        let wsum: f64 = weights.iter().sum();
        if n == 2 {
            let mut total: Option<Tensor<1>> = None;
            let mut im: Option<Tensor<1>> = None;
            let mut rw: Option<Tensor<1>> = None;
            for (ci, &w) in weights.iter().enumerate() {
                let klc = kl_free.clone().narrow(0, ci, 1).mul_scalar(c.kl_scale);
                let term = (recs[ci].clone() + rews[ci].clone() + klc).mul_scalar(w);
                total = Some(match total {
                    None => term,
                    Some(t) => t + term,
                });
                let iw = recs[ci].clone().mul_scalar(w / wsum);
                im = Some(match im {
                    None => iw,
                    Some(t) => t + iw,
                });
                let rw_ = rews[ci].clone().mul_scalar(w / wsum);
                rw = Some(match rw {
                    None => rw_,
                    Some(t) => t + rw_,
                });
            }
            let klw = kl_g
                .clone()
                .mul(Tensor::<1>::from_data(
                    burn::tensor::TensorData::new(
                        weights
                            .iter()
                            .map(|&w| (w / wsum) as f32)
                            .collect::<Vec<_>>(),
                        [nc],
                    ),
                    d,
                ))
                .sum();
            (total.unwrap(), im.unwrap(), rw.unwrap(), klw)
        } else {
            let total = recs[0].clone() + rews[0].clone() + kl_free.sum().mul_scalar(c.kl_scale);
            (total, recs[0].clone(), rews[0].clone(), kl_g.clone().sum())
        }
    }

    /// `rep.model_loss` with the free-nats clamp given from outside: group g's KL term is its KL where
    /// `active[g]` (the batch's KL of that group is above `free_nats`) and absent otherwise, where
    /// the clamp holds it at the constant `free_nats`. The same gradient as `model_loss` when
    /// `active` is this batch's own; the value differs by the clamped constants, which is why a
    /// sharded step reports `model_loss_value` instead.
    pub fn masked_model_loss(&self, rep: &Representation, active: &[bool]) -> Tensor<1> {
        let c = &self.cfg;
        let mask = Tensor::<1>::from_data(
            burn::tensor::TensorData::new(
                active
                    .iter()
                    .map(|&a| f32::from(u8::from(a)))
                    .collect::<Vec<_>>(),
                [active.len()],
            ),
            &self.device,
        );
        let kl = rep.kl_groups.clone() * mask;
        if self.nets.world.rssm.agents == 2 {
            let mut total: Option<Tensor<1>> = None;
            for (ci, &w) in self.combos().iter().enumerate() {
                let klc = kl.clone().narrow(0, ci, 1).mul_scalar(c.kl_scale);
                let term = (rep.recs[ci].clone() + rep.rews[ci].clone() + klc).mul_scalar(w);
                total = Some(match total {
                    None => term,
                    Some(t) => t + term,
                });
            }
            total.expect("at least one combination")
        } else {
            rep.recs[0].clone() + rep.rews[0].clone() + kl.sum().mul_scalar(c.kl_scale)
        }
    }

    /// Imagined self-play (paper Eq. 3–4) from detached `starts`: both agents' actions from the same
    /// action model (the opponent's on its half of the joint state), H prior steps through frozen
    /// dynamics, λ-returns, actor and value losses. The returns bootstrap from `value` unless the
    /// trainer holds a slow copy (config `value_target_every`), which then replaces it there; the value
    /// loss always trains `value`.
    pub fn behaviour(
        &self,
        world: &WorldModel,
        value: &ValueModel,
        actor: &ActorModel,
        starts: State,
        noise: &StepNoise,
    ) -> Behaviour {
        let c = &self.cfg;
        let d = &self.device;
        let rssm = frozen(&world.rssm);
        let reward = frozen(&world.reward);
        // The bootstrap values: the slow copy when config `value_target_every` is set, else the live
        // value model (Dreamer v1). Either way constants here; the value model trains on v_live.
        let value_frozen = frozen(self.value_target.as_ref().unwrap_or(value));
        let h = c.horizon;
        let cells = starts.rows();
        let ks = rssm.agents * c.stoch;
        let r_rows = cells * rssm.agents; // agent rows per step
        assert_eq!(
            noise.state.len(),
            h * cells * ks,
            "state noise for these starts"
        );
        assert_eq!(
            noise.action.len(),
            h * r_rows * ACT,
            "action noise for these starts"
        );
        let eps_s = tensor3(noise.state.clone(), [h, cells, ks], d);
        let eps_a = tensor3(noise.action.clone(), [h, r_rows, ACT], d);
        let mut st = starts.detach();
        let mut feats = Vec::with_capacity(h);
        let mut raws = Vec::with_capacity(h);
        let mut ents = Vec::new();
        for k in 0..h {
            let f = rssm.agent_feats(&st);
            let ea: Tensor<2> = eps_a.clone().narrow(0, k, 1).reshape([r_rows, ACT]);
            let (a, raw) = if c.actor_entropy > 0.0 {
                let (a, raw, ent) = actor.sample_entropy(f, ea);
                ents.push(ent);
                (a, raw)
            } else {
                actor.sample_raw(f, ea)
            };
            raws.push(raw);
            let es: Tensor<2> = eps_s.clone().narrow(0, k, 1).reshape([cells, ks]);
            st = rssm.img_step(&st, rssm.to_cell(a), es);
            feats.push(rssm.agent_feats(&st));
        }
        let all = Tensor::cat(feats, 0); // [H·R, F]
        let r: Tensor<2> = reward.forward(all.clone()).reshape([h, r_rows]);
        let v: Tensor<2> = value_frozen.forward(all.clone()).reshape([h, r_rows]);
        let (gamma, lambda) = (c.gamma, c.lambda);
        let row = |t: &Tensor<2>, k: usize| t.clone().narrow(0, k, 1);
        // R_{H−2} = r_{H−2} + γ·v_{H−1};  R_k = r_k + γ·((1−λ)·v_{k+1} + λ·R_{k+1})   (states 1..H)
        let mut rets: Vec<Tensor<2>> = vec![row(&r, h - 2) + row(&v, h - 1).mul_scalar(gamma)];
        for k in (0..h - 2).rev() {
            let next = row(&v, k + 1).mul_scalar(1.0 - lambda)
                + rets.last().unwrap().clone().mul_scalar(lambda);
            rets.push(row(&r, k) + next.mul_scalar(gamma));
        }
        rets.reverse();
        // Weights w_k = γ^k for the H−1 returns (a stop-gradient constant, as Dreamer's discount).
        let n_ret = (h - 1) as f64;
        let mut actor_terms = Vec::with_capacity(h - 1);
        let mut value_terms = Vec::with_capacity(h - 1);
        let v_live: Tensor<2> = value.forward(all.detach()).reshape([h, r_rows]);
        for (k, ret) in rets.into_iter().enumerate() {
            let w = gamma.powi(k as i32);
            actor_terms.push(ret.clone().mean().mul_scalar(w));
            let err = row(&v_live, k) - ret.detach();
            value_terms.push(err.powi_scalar(2).mean().mul_scalar(0.5 * w));
        }
        let mut actor_loss = Tensor::cat(actor_terms, 0).sum().mul_scalar(-1.0 / n_ret);
        if c.action_mean_reg > 0.0 {
            // Config `action_mean_reg`: pulls a saturated mean back to where its gradient lives.
            let raw = Tensor::cat(raws, 0);
            actor_loss = actor_loss + raw.powi_scalar(2).mean().mul_scalar(c.action_mean_reg);
        }
        if c.actor_entropy > 0.0 {
            // Config `actor_entropy`: Dreamer v2's entropy bonus, mean over imagined steps and rows.
            let ent = Tensor::cat(ents, 0).mean();
            actor_loss = actor_loss - ent.mul_scalar(c.actor_entropy);
        }
        let value_loss = Tensor::cat(value_terms, 0).sum().mul_scalar(1.0 / n_ret);
        Behaviour {
            actor_loss,
            value_loss,
            imag_reward: mean_all(r.detach()),
        }
    }
}

/// Per-combination image and reward losses (paper Eq. 2's reconstruction terms): sums over agents
/// and pixels, means over time and batch. `dec` and `rew` are the decoder's and reward head's
/// outputs for every agent feature row; `lbx` is [L, B, 3·S·S].
fn reconstruction_losses(
    dec: Tensor<2>,
    rew: Tensor<1>,
    tgt_img: Tensor<3>,
    tgt_rew: Tensor<2>,
    n: usize,
    nc: usize,
    [l, b, x]: [usize; 3],
) -> (Vec<Tensor<1>>, Vec<Tensor<1>>) {
    let lb = (l * b) as f64;
    // Per-combination image and reward losses: sum over agents and pixels, mean over time and batch.
    let (mut recs, mut rews) = (vec![], vec![]);
    if n == 2 {
        // The squared error of all combinations at once, reduced per combination before the
        // combinations are split: narrowing the full decoder output per combination costs a
        // full-size zero-filled gradient per combination in the backward pass.
        let dec5: Tensor<4> = dec.reshape([2, l, nc, b * x]);
        let tgt5: Tensor<4> = tgt_img.reshape([2, l, 1, b * x]);
        let per_combo: Tensor<1> = (dec5 - tgt5)
            .powi_scalar(2)
            .sum_dim(3)
            .sum_dim(1)
            .sum_dim(0)
            .reshape([nc])
            .mul_scalar(0.5 / lb);
        let rew4: Tensor<3> = rew.reshape([2, l, nc * b]);
        for ci in 0..nc {
            recs.push(per_combo.clone().narrow(0, ci, 1));
            let rc: Tensor<2> = rew4
                .clone()
                .reshape([2, l, nc, b])
                .narrow(2, ci, 1)
                .reshape([2, l * b]);
            rews.push(
                (rc - tgt_rew.clone())
                    .powi_scalar(2)
                    .sum()
                    .mul_scalar(0.5 / lb),
            );
        }
    } else {
        let dc: Tensor<3> = dec
            .reshape([l, 2, b * x])
            .swap_dims(0, 1)
            .reshape([2, l * b, x]);
        // Rows first, then their sum: a row is reduced in one fixed order, while burn-flex sums a
        // whole tensor of ≥ 4M elements in parallel chunks whose grouping varies run to run.
        let per_row: Tensor<3> = (dc - tgt_img).powi_scalar(2).sum_dim(2);
        recs.push(per_row.sum().mul_scalar(0.5 / lb));
        let rc: Tensor<2> = rew.reshape([l, 2, b]).swap_dims(0, 1).reshape([2, l * b]);
        rews.push((rc - tgt_rew).powi_scalar(2).sum().mul_scalar(0.5 / lb));
    }
    (recs, rews)
}
