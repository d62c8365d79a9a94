//! The data-parallel train step (config `grad_shards`, `docs/dlc.md#determinism`): the batch's
//! sequences split into shards whose forward and backward passes run on rayon threads, their
//! gradients summed in shard order, so the result depends on the shard count, never on the threads;
//! then the three optimizers' updates.

use crate::model::Nets;
use crate::nets::scalar;
use crate::replay::Batch;
use crate::rng::Rng;
use crate::train::{Behaviour, Losses, Representation, StepMetrics, StepNoise, Trainer};
use burn::optim::GradientsParams;

impl Trainer {
    /// One train step on `batch`: model update, then behaviour update (`docs/dlc.md#training-loop`),
    /// on the gradients of [`Trainer::gradients`].
    pub fn train_step(&mut self, batch: &Batch, rng: &mut Rng) -> StepMetrics {
        let every = self.cfg.value_target_every as u64;
        if every > 0 && self.steps.is_multiple_of(every) {
            self.refresh_value_target();
        }
        let grads = self.gradients(batch, rng);
        let losses = grads.losses(self);
        let StepGrads {
            world: g_world,
            value: g_value,
            actor: g_actor,
            ..
        } = grads;
        let (world, gw) = self.opt_model.step(self.nets.world.clone(), g_world);
        let (value, gv) = self.opt_value.step(self.nets.value.clone(), g_value);
        let (actor, ga) = if self.steps < self.cfg.actor_warmup as u64 {
            // Warm-up (config `actor_warmup`): the actor's gradient is computed but not applied, and
            // its optimizer state stays untouched.
            (
                self.nets.actor.clone(),
                crate::optim::global_norm(&self.nets.actor, &g_actor),
            )
        } else {
            self.opt_actor.step(self.nets.actor.clone(), g_actor)
        };
        self.nets = Nets {
            world,
            value,
            actor,
        };
        self.steps += 1;
        StepMetrics {
            losses,
            model_grad_norm: gw,
            actor_grad_norm: ga,
            value_grad_norm: gv,
        }
    }

    /// The gradients of one train step's objective on `batch` (what [`Trainer::train_step`]
    /// applies), the batch split into `grad_shards` data-parallel shards.
    ///
    /// Each shard runs the forward pass of its sequences on its own parameter leaves (shard 0 the live
    /// ones, the others fresh copies with the same values: burn merges autodiff graphs that share a
    /// node and holds a graph's lock through its whole backward pass, so shared leaves would
    /// serialise the shards). The free-nats clamp is then decided on the whole batch's KL per group,
    /// each shard's loss is weighted by its share of the sequences, the backward passes run, and the
    /// gradients are summed in shard order (deterministic whatever the threads). With one shard this
    /// is the plain step, drawing its noise from `rng` itself; with k shards, shard i draws from a
    /// stream seeded by the i-th draw of `rng`.
    pub fn gradients(&self, batch: &Batch, rng: &mut Rng) -> StepGrads {
        use rayon::prelude::*;
        let jobs: Vec<(usize, (Batch, StepNoise))> = self
            .step_inputs(batch, rng)
            .into_iter()
            .enumerate()
            .collect();
        let k = jobs.len();
        let total_b = batch.b as f64;
        let passes: Vec<ShardPass> = jobs
            .into_par_iter()
            .map(|(i, (shard, noise))| {
                let nets = self.shard_nets(i);
                let rep = self.representation(&nets.world, &shard, &noise);
                let beh = self.behaviour(
                    &nets.world,
                    &nets.value,
                    &nets.actor,
                    rep.starts.clone(),
                    &noise,
                );
                let frac = shard.b as f64 / total_b;
                ShardPass {
                    nets,
                    rep,
                    beh,
                    frac,
                }
            })
            .collect();
        // Free nats on the whole batch (docs/dlc.md#representation-learning): a group's KL is the
        // shard-weighted mean.
        let mut kl_groups = vec![];
        for p in &passes {
            let v = crate::nets::to_vec(p.rep.kl_groups.clone());
            kl_groups.resize(v.len(), 0.0);
            for (acc, x) in kl_groups.iter_mut().zip(v) {
                *acc += p.frac * x as f64;
            }
        }
        let active: Vec<bool> = kl_groups.iter().map(|&v| v > self.cfg.free_nats).collect();
        let outs: Vec<([GradientsParams; 3], ShardScalars)> = passes
            .into_par_iter()
            .map(|p| {
                let mut total = self.masked_model_loss(&p.rep, &active)
                    + p.beh.actor_loss.clone()
                    + p.beh.value_loss.clone();
                if k > 1 {
                    total = total.mul_scalar(p.frac);
                }
                let mut g = total.backward();
                let grads = [
                    GradientsParams::from_module(&mut g, &p.nets.world),
                    GradientsParams::from_module(&mut g, &p.nets.value),
                    GradientsParams::from_module(&mut g, &p.nets.actor),
                ];
                (grads, ShardScalars::read(p))
            })
            .collect();
        let mut outs = outs.into_iter();
        let ([mut world, mut value, mut actor], first) = outs.next().expect("one shard");
        let mut parts = vec![first];
        for ([gw, gv, ga], sc) in outs {
            crate::optim::add_grads(&self.nets.world, &mut world, gw);
            crate::optim::add_grads(&self.nets.value, &mut value, gv);
            crate::optim::add_grads(&self.nets.actor, &mut actor, ga);
            parts.push(sc);
        }
        StepGrads {
            world,
            value,
            actor,
            parts,
            kl_groups,
        }
    }
    /// The parameters shard `i` runs on: the live leaves for shard 0, fresh leaves with the same
    /// values for the others (see [`Trainer::gradients`]).
    pub fn shard_nets(&self, i: usize) -> Nets {
        if i == 0 {
            return self.nets.clone();
        }
        Nets {
            world: crate::nets::fresh_leaves(&self.nets.world),
            value: crate::nets::fresh_leaves(&self.nets.value),
            actor: crate::nets::fresh_leaves(&self.nets.actor),
        }
    }

    /// The shards of `batch` (config `grad_shards`) and the noise each one's pass draws, in shard
    /// order: what [`Trainer::gradients`] runs on, and what `harness step-case` hands an outside
    /// implementation of the step. One shard draws its noise from `rng` itself; with k shards, shard
    /// i draws from a stream seeded by the i-th draw of `rng`.
    pub fn step_inputs(&self, batch: &Batch, rng: &mut Rng) -> Vec<(Batch, StepNoise)> {
        let k = self.cfg.grad_shards.clamp(1, batch.b);
        let mut rngs: Vec<Rng> = match k {
            1 => vec![],
            _ => (0..k).map(|_| Rng::new(rng.next_u64())).collect(),
        };
        batch
            .shards(k)
            .into_iter()
            .enumerate()
            .map(|(i, shard)| {
                let r = if k == 1 { &mut *rng } else { &mut rngs[i] };
                let noise = StepNoise::draw(&self.cfg, shard.b, r);
                (shard, noise)
            })
            .collect()
    }

    /// The whole batch's model loss from the shards' parts: Σ_c w_c·(image_c + reward_c +
    /// kl_scale·max(KL_c, free_nats)), each part the shard-weighted mean.
    fn model_loss_value(&self, parts: &[ShardScalars], kl_groups: &[f64]) -> f64 {
        let c = &self.cfg;
        let part =
            |f: &dyn Fn(&ShardScalars) -> f64| parts.iter().map(|p| p.frac * f(p)).sum::<f64>();
        let kl_term = |g: usize| c.kl_scale * kl_groups[g].max(c.free_nats);
        if self.nets.world.rssm.agents == 2 {
            self.combos()
                .iter()
                .enumerate()
                .map(|(ci, &w)| w * (part(&|p| p.recs[ci] + p.rews[ci]) + kl_term(ci)))
                .sum()
        } else {
            part(&|p| p.recs[0] + p.rews[0]) + (0..kl_groups.len()).map(kl_term).sum::<f64>()
        }
    }
}

/// A train step's summed gradients per optimizer group, and the shards' scalars for its metrics.
pub struct StepGrads {
    pub world: GradientsParams,
    pub value: GradientsParams,
    pub actor: GradientsParams,
    parts: Vec<ShardScalars>,
    kl_groups: Vec<f64>,
}

impl StepGrads {
    /// The step's reported losses: each the shards' sequence-weighted mean; the model loss is one
    /// shard's own f32 loss (so train.csv is what it was before shards), else recomputed from the
    /// parts with the whole batch's free-nats clamp.
    pub fn losses(&self, tr: &Trainer) -> Losses {
        let mean = |f: fn(&Losses) -> f64| {
            self.parts
                .iter()
                .map(|p| p.frac * f(&p.losses))
                .sum::<f64>()
        };
        Losses {
            model_loss: match self.parts.as_slice() {
                [one] => one.losses.model_loss,
                _ => tr.model_loss_value(&self.parts, &self.kl_groups),
            },
            image_loss: mean(|l| l.image_loss),
            reward_loss: mean(|l| l.reward_loss),
            kl: mean(|l| l.kl),
            image_loss_pred: mean(|l| l.image_loss_pred),
            actor_loss: mean(|l| l.actor_loss),
            value_loss: mean(|l| l.value_loss),
            imag_reward: mean(|l| l.imag_reward),
        }
    }
}

/// One shard's forward pass, kept for its backward pass.
struct ShardPass {
    nets: Nets,
    rep: Representation,
    beh: Behaviour,
    /// Share of the batch's sequences.
    frac: f64,
}

/// One shard's reported scalars (each a mean over the shard's sequences).
struct ShardScalars {
    frac: f64,
    /// The shard's own losses (`model_loss` with its free-nats clamp on its own KL).
    losses: Losses,
    recs: Vec<f64>,
    rews: Vec<f64>,
}

impl ShardScalars {
    fn read(p: ShardPass) -> Self {
        let (rep, beh) = (p.rep, p.beh);
        Self {
            frac: p.frac,
            losses: Losses {
                model_loss: scalar(rep.model_loss),
                image_loss: scalar(rep.image_loss),
                reward_loss: scalar(rep.reward_loss),
                kl: scalar(rep.kl),
                image_loss_pred: rep.image_loss_pred.map(scalar).unwrap_or(0.0),
                actor_loss: scalar(beh.actor_loss),
                value_loss: scalar(beh.value_loss),
                imag_reward: scalar(beh.imag_reward),
            },
            recs: rep.recs.into_iter().map(scalar).collect(),
            rews: rep.rews.into_iter().map(scalar).collect(),
        }
    }
}
