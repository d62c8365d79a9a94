//! The recurrent state-space model (`docs/dlc.md#networks`): one cell that is either *joint* (both
//! agents' latent states in one GRU, `joint` and `dlc`) or *individual* (one agent per cell; the two
//! cars are two rows of the batch and never interact).
//!
//! Layouts. A cell holds `n = method.cell_agents()` agents; a state is `deter [M, n·deter]`,
//! `stoch [M, n·stoch]` with agent halves side by side (agent 1 first). For the heads every agent's
//! feature is one row: [`Rssm::agent_feats`] returns `[2·J, deter + stoch]`, **agent-major** (all agent-1
//! rows, then all agent-2 rows), where J is the number of two-car samples. For `individual` M = 2J and
//! rows are already agent-major; for the joint cell M = J. [`Rssm::to_cell`] is the inverse layout
//! change for per-agent inputs (actions, embeddings).

use crate::nets::{GruCell, Mlp, kl_diag, mean_std, swap_halves};
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor};

/// Filter state of M cells.
#[derive(Clone, Debug)]
pub struct State {
    pub deter: Tensor<2>,
    pub stoch: Tensor<2>,
    pub mean: Tensor<2>,
    pub std: Tensor<2>,
}

impl State {
    pub fn detach(self) -> State {
        State {
            deter: self.deter.detach(),
            stoch: self.stoch.detach(),
            mean: self.mean.detach(),
            std: self.std.detach(),
        }
    }

    pub fn rows(&self) -> usize {
        self.deter.dims()[0]
    }

    /// Concatenate states along the batch.
    pub fn cat(v: Vec<State>) -> State {
        let mut d = vec![];
        let mut s = vec![];
        let mut m = vec![];
        let mut sd = vec![];
        for x in v {
            d.push(x.deter);
            s.push(x.stoch);
            m.push(x.mean);
            sd.push(x.std);
        }
        State {
            deter: Tensor::cat(d, 0),
            stoch: Tensor::cat(s, 0),
            mean: Tensor::cat(m, 0),
            std: Tensor::cat(sd, 0),
        }
    }
}

#[derive(Module, Debug)]
pub struct Rssm {
    /// Dense(n·(stoch + 3) → n·hidden, ELU) before the GRU.
    pub img_in: Linear,
    /// GRU(n·hidden → n·deter).
    pub gru: GruCell,
    /// Dense(n·deter → n·hidden, ELU) → Dense(→ mean n·stoch, std n·stoch): the prior.
    pub img_out: Mlp,
    /// Dense(n·deter + n·embed → n·hidden, ELU) → Dense(→ mean, std): the posterior.
    pub obs_out: Mlp,
    pub agents: usize,
    pub deter: usize,
    pub stoch: usize,
    pub min_std: f64,
    pub symmetrize: bool,
}

/// Action size per agent (steer, gas, brake).
pub const ACT: usize = 3;

impl Rssm {
    /// Every size of the cell is a config field; a builder would only rename them.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        agents: usize,
        deter: usize,
        stoch: usize,
        hidden: usize,
        embed: usize,
        min_std: f64,
        symmetrize: bool,
        fused_gru: bool,
        simd_math: bool,
        d: &Device,
    ) -> Self {
        let n = agents;
        Self {
            img_in: LinearConfig::new(n * (stoch + ACT), n * hidden).init(d),
            gru: GruCell::new(n * hidden, n * deter, fused_gru, simd_math, d),
            img_out: Mlp::new(&[n * deter, n * hidden, 2 * n * stoch], false, simd_math, d),
            obs_out: Mlp::new(
                &[n * deter + n * embed, n * hidden, 2 * n * stoch],
                false,
                simd_math,
                d,
            ),
            agents,
            deter,
            stoch,
            min_std,
            symmetrize: symmetrize && agents == 2,
        }
    }

    /// Zero state for `m` cells (Dreamer's initial state).
    pub fn initial(&self, m: usize, d: &Device) -> State {
        let n = self.agents;
        State {
            deter: Tensor::zeros([m, n * self.deter], d),
            stoch: Tensor::zeros([m, n * self.stoch], d),
            mean: Tensor::zeros([m, n * self.stoch], d),
            std: Tensor::ones([m, n * self.stoch], d),
        }
    }

    /// Runs `f` in both agent orders and averages (`docs/dlc.md#networks`): inputs are stacked with
    /// their halves swapped along the batch, one cell call of 2M rows, the second half swapped back.
    fn symmetric<const K: usize>(
        &self,
        inputs: [Tensor<2>; K],
        f: impl Fn([Tensor<2>; K]) -> Vec<Tensor<2>>,
    ) -> Vec<Tensor<2>> {
        if !self.symmetrize {
            return f(inputs);
        }
        let m = inputs[0].dims()[0];
        let stacked = inputs.map(|x| Tensor::cat(vec![x.clone(), swap_halves(x)], 0));
        f(stacked)
            .into_iter()
            .map(|y| (y.clone().narrow(0, 0, m) + swap_halves(y.narrow(0, m, m))).mul_scalar(0.5))
            .collect()
    }

    /// Concatenates `a` (width `ka` per agent) and `b` (width `kb` per agent) keeping each agent's
    /// parts together, [a¹ b¹ a² b²], so that swapping the agents' halves of the inputs swaps the
    /// agents (order independence, `docs/dlc.md#networks`). One agent: [a b].
    fn per_agent_concat(&self, a: Tensor<2>, ka: usize, b: Tensor<2>, kb: usize) -> Tensor<2> {
        if self.agents == 2 {
            Tensor::cat(
                vec![
                    a.clone().narrow(1, 0, ka),
                    b.clone().narrow(1, 0, kb),
                    a.narrow(1, ka, ka),
                    b.narrow(1, kb, kb),
                ],
                1,
            )
        } else {
            Tensor::cat(vec![a, b], 1)
        }
    }

    /// One prior step without sampling: (stoch, action, deter) → (deter', mean, std).
    pub fn prior_params(
        &self,
        stoch: Tensor<2>,
        act: Tensor<2>,
        deter: Tensor<2>,
    ) -> (Tensor<2>, Tensor<2>, Tensor<2>) {
        let k = self.agents * self.stoch;
        let mut out = self.symmetric([stoch, act, deter], |[s, a, h]| {
            let x = self.per_agent_concat(s, self.stoch, a, ACT);
            // The ELU after img_in follows the cell's config `simd_math`, as its stacks do.
            let x = crate::nets::elu(self.img_in.forward(x), self.img_out.simd);
            let h = self.gru.forward(x, h);
            let (m, sd) = mean_std(self.img_out.forward(h.clone()), k, self.min_std);
            vec![h, m, sd]
        });
        let sd = out.pop().unwrap();
        let m = out.pop().unwrap();
        let h = out.pop().unwrap();
        (h, m, sd)
    }

    /// Prior step ("imagine 1 step"): reparameterised sample stoch = mean + std·eps.
    pub fn img_step(&self, prev: &State, act: Tensor<2>, eps: Tensor<2>) -> State {
        let (deter, mean, std) = self.prior_params(prev.stoch.clone(), act, prev.deter.clone());
        let stoch = mean.clone() + std.clone() * eps;
        State {
            deter,
            stoch,
            mean,
            std,
        }
    }

    /// Posterior parameters from the prior's deter and the embeddings (per-agent halves for joint).
    pub fn post_params(&self, deter: Tensor<2>, emb: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let k = self.agents * self.stoch;
        let mut out = self.symmetric([deter, emb], |[h, e]| {
            let ke = e.dims()[1] / self.agents;
            let x = self.per_agent_concat(h, self.deter, e, ke);
            let (m, sd) = mean_std(self.obs_out.forward(x), k, self.min_std);
            vec![m, sd]
        });
        let sd = out.pop().unwrap();
        let m = out.pop().unwrap();
        (m, sd)
    }

    /// Posterior step ("observe 1 step"): keeps the prior's deter.
    pub fn obs_step(&self, prior: &State, emb: Tensor<2>, eps: Tensor<2>) -> State {
        let (mean, std) = self.post_params(prior.deter.clone(), emb);
        let stoch = mean.clone() + std.clone() * eps;
        State {
            deter: prior.deter.clone(),
            stoch,
            mean,
            std,
        }
    }

    /// One filtering step ("observe"): the prior's parameters from `prev` and the action, then the
    /// posterior from the embedding, sampled with `eps`. Returns the posterior and the prior's
    /// mean and std (for the KL term).
    pub fn observe_step(
        &self,
        prev: &State,
        act: Tensor<2>,
        emb: Tensor<2>,
        eps: Tensor<2>,
    ) -> (State, Tensor<2>, Tensor<2>) {
        let (deter, prior_mean, prior_std) =
            self.prior_params(prev.stoch.clone(), act, prev.deter.clone());
        let (mean, std) = self.post_params(deter.clone(), emb);
        let stoch = mean.clone() + std.clone() * eps;
        let post = State {
            deter,
            stoch,
            mean,
            std,
        };
        (post, prior_mean, prior_std)
    }

    /// Per-agent features [2J, deter + stoch], agent-major (see the module doc).
    pub fn agent_feats(&self, s: &State) -> Tensor<2> {
        if self.agents == 1 {
            return Tensor::cat(vec![s.deter.clone(), s.stoch.clone()], 1);
        }
        let (kd, ks) = (self.deter, self.stoch);
        let f1 = Tensor::cat(
            vec![
                s.deter.clone().narrow(1, 0, kd),
                s.stoch.clone().narrow(1, 0, ks),
            ],
            1,
        );
        let f2 = Tensor::cat(
            vec![
                s.deter.clone().narrow(1, kd, kd),
                s.stoch.clone().narrow(1, ks, ks),
            ],
            1,
        );
        Tensor::cat(vec![f1, f2], 0)
    }

    /// Per-agent rows [2J, k] (agent-major) → cell layout [M, n·k].
    pub fn to_cell(&self, x: Tensor<2>) -> Tensor<2> {
        if self.agents == 1 {
            return x;
        }
        let j = x.dims()[0] / 2;
        Tensor::cat(vec![x.clone().narrow(0, 0, j), x.narrow(0, j, j)], 1)
    }

    /// KL(post‖prior) summed over the cell's stochastic dims: [M] (`docs/dlc.md#representation-learning`:
    /// the 60 joint dims for the joint cell, the 30 of one agent for `individual`).
    pub fn kl(&self, post: &State, prior: &State) -> Tensor<1> {
        let m = post.rows();
        kl_diag(
            post.mean.clone(),
            post.std.clone(),
            prior.mean.clone(),
            prior.std.clone(),
        )
        .sum_dim(1)
        .reshape([m])
    }
}
