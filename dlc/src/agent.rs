//! Acting (`docs/dlc.md#acting`): every racing car runs its own copy of the filter from its own
//! point of view (decentralised), ego first in its joint state.
//!
//! * `individual`: own image → own embedding → own RSSM.
//! * `joint`: own image **and the opponent's true image and previous action** (privileged, by
//!   definition of the baseline).
//! * `dlc`: own image → (z^i, z̃^¬i) from encoder and observer; the opponent's previous action is the
//!   action model's mode on the opponent half of the ego's joint state, ã^¬i = q_φ(s̃^¬i) **[choice]**.
//!
//! Training adds Gaussian exploration noise (std 0.3, clipped) to a sampled action and samples the
//! posterior; evaluation uses the action mode and the posterior mean **[choice]**, so a trained agent is a
//! deterministic function of what it has seen (reproducible tournaments, bit-identical after reload).
//!
//! Several cars can be stepped together (one batched forward): [`Racer`] holds K filters.

use crate::config::{DlcConfig, Method};
use crate::model::{ActorModel, WorldModel};
use crate::nets::{inference, tensor2, tensor4, to_vec};
use crate::replay::{downsample, push_chw};
use crate::rng::Rng;
use crate::rssm::{ACT, State};
use burn::tensor::{Device, Tensor};

/// The env's frame side.
pub const ENV_SIZE: usize = 96;

/// Policy space [−1, 1]³ → env action (steer, gas, brake), by the config's [`crate::config::ActionMap`]
/// (paper: gas and brake (a + 1)/2 **[choice]**, `docs/dlc.md#networks`).
pub fn to_env_action(cfg: &DlcConfig, a: [f32; ACT]) -> [f32; 3] {
    cfg.action_map.to_env(a)
}

/// Networks needed to act: copies on the inner backend of `device`, without autodiff (see
/// [`inference`]: no graph record is made, or leaked, while racing).
#[derive(Clone, Debug)]
pub struct Policy {
    pub cfg: DlcConfig,
    /// `device` without autodiff: every tensor an agent makes while acting lives here.
    pub device: Device,
    pub world: WorldModel,
    pub actor: ActorModel,
}

impl Policy {
    pub fn new(cfg: &DlcConfig, device: &Device, world: &WorldModel, actor: &ActorModel) -> Self {
        Self {
            cfg: cfg.clone(),
            device: device.clone().without_autodiff(),
            world: inference(world),
            actor: inference(actor),
        }
    }
}

/// What one car sees at a step.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// Own 96×96×3 frame (or already at the network size).
    pub own: &'a [u8],
    /// `joint` only: the opponent's true frame and the action it took at the previous step (policy
    /// space). None when racing alone **[choice]**: the ego frame and a zero action stand in.
    pub opponent: Option<(&'a [u8], [f32; ACT])>,
}

/// K decentralised filters stepped together.
#[derive(Clone, Debug)]
pub struct Racer {
    pub policy: Policy,
    pub training: bool,
    k: usize,
    state: State,
    /// Previous actions in cell layout [K, n·3] (ego, then opponent for joint cells).
    prev: Vec<f32>,
}

impl Racer {
    pub fn new(policy: Policy, cars: usize, training: bool) -> Self {
        let state = policy.world.rssm.initial(cars, &policy.device);
        let n = policy.world.rssm.agents;
        Self {
            policy,
            training,
            k: cars,
            state,
            prev: vec![0.0; cars * n * ACT],
        }
    }

    pub fn cars(&self) -> usize {
        self.k
    }

    /// Back to the initial state (new race).
    pub fn reset(&mut self) {
        let n = self.policy.world.rssm.agents;
        self.state = self.policy.world.rssm.initial(self.k, &self.policy.device);
        self.prev = vec![0.0; self.k * n * ACT];
    }

    fn images(&self, frames: &[&[u8]]) -> Tensor<4> {
        let s = self.policy.cfg.image_size;
        let mut v = Vec::with_capacity(frames.len() * 3 * s * s);
        for f in frames {
            let small = if f.len() == s * s * 3 {
                f.to_vec()
            } else {
                downsample(f, ENV_SIZE, s)
            };
            push_chw(&small, s, &mut v);
        }
        tensor4(v, [frames.len(), 3, s, s], &self.policy.device)
    }

    /// One step for all K cars: update each filter with its view, return each car's action in policy
    /// space [−1, 1]³ (map with [`to_env_action`]). `rng` is used only when training.
    pub fn act(&mut self, views: &[View], rng: &mut Rng) -> Vec<[f32; ACT]> {
        assert_eq!(views.len(), self.k, "one view per car");
        let p = &self.policy;
        let c = &p.cfg;
        let d = &p.device;
        let k = self.k;
        let rssm = &p.world.rssm;
        let n = rssm.agents;
        let own = self.images(&views.iter().map(|v| v.own).collect::<Vec<_>>());
        let z = p.world.encoder.forward(own.clone());
        let e = z.dims()[1];
        // Privileged opponent actions (joint) overwrite the opponent half of `prev`.
        if c.method == Method::Joint {
            for (i, v) in views.iter().enumerate() {
                let a = v.opponent.map(|o| o.1).unwrap_or([0.0; ACT]);
                self.prev[i * 2 * ACT + ACT..(i + 1) * 2 * ACT].copy_from_slice(&a);
            }
        }
        let emb = match c.method {
            Method::Individual => z,
            Method::Joint => {
                let opp: Vec<&[u8]> = views
                    .iter()
                    .map(|v| v.opponent.map(|o| o.0).unwrap_or(v.own))
                    .collect();
                let zo = p.world.encoder.forward(self.images(&opp));
                Tensor::cat(vec![z, zo], 1)
            }
            Method::Dlc => {
                let zp = p
                    .world
                    .observer
                    .as_ref()
                    .expect("dlc observer")
                    .forward(own);
                Tensor::cat(vec![z, zp], 1)
            }
        };
        debug_assert_eq!(emb.dims(), [k, n * e]);
        let prev = tensor2(self.prev.clone(), [k, n * ACT], d);
        let (h, pm, ps) =
            rssm.prior_params(self.state.stoch.clone(), prev, self.state.deter.clone());
        let _ = (pm, ps);
        let (qm, qs) = rssm.post_params(h.clone(), emb);
        let ks = n * c.stoch;
        let stoch = if self.training {
            qm.clone() + qs.clone() * tensor2(rng.normals(k * ks), [k, ks], d)
        } else {
            qm.clone()
        };
        self.state = State {
            deter: h,
            stoch,
            mean: qm,
            std: qs,
        };
        let feats = rssm.agent_feats(&self.state); // [K·n/… ] agent-major: ego rows first
        let ego: Tensor<2> = feats.clone().narrow(0, 0, k);
        let acts: Vec<f32> = if self.training {
            let s = p
                .actor
                .sample(ego, tensor2(rng.normals(k * ACT), [k, ACT], d));
            let mut a = to_vec(s);
            for x in a.iter_mut() {
                let noise = rng.normals(1)[0] as f64 * c.expl_noise;
                *x = (*x as f64 + noise).clamp(-1.0, 1.0) as f32;
            }
            a
        } else {
            to_vec(p.actor.mode(ego))
        };
        let mut out = Vec::with_capacity(k);
        for i in 0..k {
            let a = [acts[i * ACT], acts[i * ACT + 1], acts[i * ACT + 2]];
            self.prev[i * n * ACT..i * n * ACT + ACT].copy_from_slice(&a);
            out.push(a);
        }
        if c.method == Method::Dlc {
            // ã^¬i: mode of the shared action model on the opponent half (docs/dlc.md#acting).
            let opp = to_vec(p.actor.mode(feats.narrow(0, k, k)));
            for i in 0..k {
                self.prev[i * 2 * ACT + ACT..(i + 1) * 2 * ACT]
                    .copy_from_slice(&opp[i * ACT..(i + 1) * ACT]);
            }
        }
        out
    }
}
