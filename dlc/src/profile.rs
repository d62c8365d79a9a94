//! `harness bench-train --profile`: where a train step's time goes, by phase
//! (`docs/experiments.md#the-train-steps-flops-and-this-machines-limit`). The step is taken apart
//! into its phases, run one after another on the benchmark's threads, shard by shard: the world model's forward pass (encoder, filter,
//! decoder and reward head, the losses) and its backward pass, imagination's forward pass (the rollout,
//! the heads over it, the returns, the actor and value losses), the actor's and the value model's
//! backward passes, and the three optimizer steps. The three backward passes are separate here (the
//! step runs one over the sum), which costs the same work: their graphs share no tracked node.

use crate::optim::add_grads;
use crate::replay::Batch;
use crate::rng::Rng;
use crate::train::Trainer;
use burn::optim::GradientsParams;
use serde::Serialize;
use std::time::Instant;

/// Milliseconds per train step in each phase, and their sum.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Phases {
    pub world_forward_ms: f64,
    pub world_backward_ms: f64,
    pub imagination_forward_ms: f64,
    pub actor_backward_ms: f64,
    pub value_backward_ms: f64,
    pub optimizer_ms: f64,
    /// Noise draws, gradient collection and the shards' sums.
    pub other_ms: f64,
    pub total_ms: f64,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// One train step of `tr` on `batch`, phase by phase; adds its times to `p`.
pub fn profile_step(tr: &mut Trainer, batch: &Batch, rng: &mut Rng, p: &mut Phases) {
    let start = Instant::now();
    let mut grads: Option<[GradientsParams; 3]> = None;
    let inputs = tr.step_inputs(batch, rng);
    let k = inputs.len() as f64;
    for (i, (shard, noise)) in inputs.into_iter().enumerate() {
        let nets = tr.shard_nets(i);
        let t = Instant::now();
        let rep = tr.representation(&nets.world, &shard, &noise);
        p.world_forward_ms += ms(t);
        let t = Instant::now();
        let beh = tr.behaviour(&nets.world, &nets.value, &nets.actor, rep.starts, &noise);
        p.imagination_forward_ms += ms(t);
        let scale = |x: burn::tensor::Tensor<1>| if k > 1.0 { x.div_scalar(k) } else { x };
        let t = Instant::now();
        let mut gw = scale(rep.model_loss).backward();
        p.world_backward_ms += ms(t);
        let t = Instant::now();
        let mut ga = scale(beh.actor_loss).backward();
        p.actor_backward_ms += ms(t);
        let t = Instant::now();
        let mut gv = scale(beh.value_loss).backward();
        p.value_backward_ms += ms(t);
        let shard_grads = [
            GradientsParams::from_module(&mut gw, &nets.world),
            GradientsParams::from_module(&mut gv, &nets.value),
            GradientsParams::from_module(&mut ga, &nets.actor),
        ];
        grads = Some(match grads {
            None => shard_grads,
            Some([mut w, mut v, mut a]) => {
                let [sw, sv, sa] = shard_grads;
                add_grads(&tr.nets.world, &mut w, sw);
                add_grads(&tr.nets.value, &mut v, sv);
                add_grads(&tr.nets.actor, &mut a, sa);
                [w, v, a]
            }
        });
    }
    let [gw, gv, ga] = grads.expect("at least one shard");
    let t = Instant::now();
    let (world, _) = tr.opt_model.step(tr.nets.world.clone(), gw);
    let (value, _) = tr.opt_value.step(tr.nets.value.clone(), gv);
    let (actor, _) = tr.opt_actor.step(tr.nets.actor.clone(), ga);
    tr.nets = crate::model::Nets {
        world,
        value,
        actor,
    };
    p.optimizer_ms += ms(t);
    let total = ms(start);
    p.total_ms += total;
    p.other_ms = p.total_ms
        - (p.world_forward_ms
            + p.world_backward_ms
            + p.imagination_forward_ms
            + p.actor_backward_ms
            + p.value_backward_ms
            + p.optimizer_ms);
}

impl Phases {
    /// Each field divided by `n` (a mean over `n` profiled steps).
    pub fn per_step(self, n: usize) -> Self {
        let n = n.max(1) as f64;
        Self {
            world_forward_ms: self.world_forward_ms / n,
            world_backward_ms: self.world_backward_ms / n,
            imagination_forward_ms: self.imagination_forward_ms / n,
            actor_backward_ms: self.actor_backward_ms / n,
            value_backward_ms: self.value_backward_ms / n,
            optimizer_ms: self.optimizer_ms / n,
            other_ms: self.other_ms / n,
            total_ms: self.total_ms / n,
        }
    }
}
