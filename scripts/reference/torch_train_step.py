#!/usr/bin/env python3
"""PyTorch reference of one DLC train step: the same networks, losses and optimizer as `dlc/`
(docs/dlc.md, sections networks, representation learning and behaviour learning), written by hand
so the two can be read side by side. Two uses:

- **Timing** against `harness bench-train` on the same CPU and thread count (run by hand):

      pip install torch        # any torch >= 2.0
      python3 scripts/reference/torch_train_step.py --method dlc --preset quick --threads 2 --steps 5
      python3 scripts/reference/torch_train_step.py --config results/runs/X/config.json

  It prints one JSON line with the median seconds per train step. Inputs are synthetic (random
  frames, torch's own noise), as in the Rust benchmark: the timing does not depend on them. The
  whole batch runs as one pass (torch threads its ops itself; burn splits it into `grad_shards`).

- **Exactness**: `train_step(nets, cfg, shards, adams, steps_before)` takes given weights, batch
  shards and noise, which is how `check_torch_step.py` feeds it the files `harness step-case`
  writes and compares losses, gradients and updated parameters with burn's.

Layouts mirror the Rust code: joint cells hold agent halves side by side, features are agent-major,
the joint cell is run in both agent orders and averaged; imagination runs through the world and
value models with their parameters frozen, so each optimizer sees only its loss. Presets below
mirror `dlc/src/config.rs`; `--config` reads the exact config a run wrote.
"""
import argparse
import json
import math
import statistics
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

PAPER = dict(image_size=96, cnn_depth=32, deter=200, stoch=30, rssm_hidden=300, head_units=400, min_std=0.1,
             symmetrize=True, free_nats=3.0, kl_scale=1.0, combo_weights=[2.0, 1.0, 1.0], horizon=15, gamma=0.99,
             **{'lambda': 0.95}, model_lr=6e-4, value_lr=6e-4, actor_lr=8e-5, adam_eps=1e-7, grad_clip=100.0,
             action_mean_scale=5.0, action_init_std=5.0, action_min_std=1e-4, batch=50, seq_len=50)
QUICK = dict(PAPER, image_size=32, cnn_depth=8, deter=64, stoch=16, rssm_hidden=64, head_units=64, horizon=10,
             batch=12, seq_len=16, model_lr=1e-3, value_lr=1e-3, actor_lr=4e-4, action_init_std=1.0, actor_warmup=240)
SMOKE = dict(PAPER, image_size=32, cnn_depth=4, deter=16, stoch=4, rssm_hidden=16, head_units=16, horizon=4,
             batch=3, seq_len=6)
# `long` trains `quick`'s networks for longer; its step is `quick`'s.
PRESETS = dict(paper=PAPER, long=QUICK, quick=QUICK, smoke=SMOKE)

# (kernel, stride, output_padding) per layer, as conv_geometry() in dlc/src/config.rs.
GEOMETRY = {
    96: ([(4, 3, 0), (4, 2, 0), (4, 2, 0), (4, 2, 0)], [(5, 2, 0), (5, 2, 0), (6, 2, 1), (6, 3, 0)]),
    32: ([(4, 2, 0), (4, 2, 0), (4, 2, 0), (2, 1, 0)], [(2, 1, 0), (4, 2, 0), (4, 2, 0), (6, 2, 0)]),
}
ACT = 3


def mlp(dims, act_last=False):
    layers = []
    for i in range(len(dims) - 1):
        layers.append(nn.Linear(dims[i], dims[i + 1]))
        if i + 2 < len(dims) or act_last:
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


class Encoder(nn.Module):
    def __init__(self, d, geom):
        super().__init__()
        ch = [3, d, 2 * d, 4 * d, 8 * d]
        self.convs = nn.ModuleList(nn.Conv2d(ch[i], ch[i + 1], k, s) for i, (k, s, _) in enumerate(geom))

    def forward(self, x):
        for c in self.convs:
            x = F.relu(c(x))
        return x.flatten(1)


class Decoder(nn.Module):
    def __init__(self, feat, d, geom):
        super().__init__()
        self.width = 32 * d
        ch = [self.width, 4 * d, 2 * d, d, 3]
        self.fc = nn.Linear(feat, self.width)
        self.deconvs = nn.ModuleList(nn.ConvTranspose2d(ch[i], ch[i + 1], k, s, output_padding=op)
                                     for i, (k, s, op) in enumerate(geom))

    def forward(self, f):
        y = self.fc(f).view(-1, self.width, 1, 1)
        for i, dc in enumerate(self.deconvs):
            y = dc(y)
            if i + 1 < len(self.deconvs):
                y = F.relu(y)
        return y


def swap(x):
    k = x.shape[1] // 2
    return torch.cat([x[:, k:], x[:, :k]], 1)


class GRUCell(nn.Module):
    """Keras GRUCell(reset_after=True), as dlc/src/nets.rs."""

    def __init__(self, d_in, n):
        super().__init__()
        self.n = n
        self.inp = nn.Linear(d_in, 3 * n)
        self.hid = nn.Linear(n, 3 * n)

    def forward(self, x, h):
        n = self.n
        gx, gh = self.inp(x), self.hid(h)
        r = torch.sigmoid(gx[:, :n] + gh[:, :n])
        z = torch.sigmoid(gx[:, n:2 * n] + gh[:, n:2 * n])
        c = torch.tanh(gx[:, 2 * n:] + r * gh[:, 2 * n:])
        return z * h + (1 - z) * c


class Rssm(nn.Module):
    def __init__(self, agents, deter, stoch, hidden, embed, min_std, symmetrize):
        super().__init__()
        n = agents
        self.n, self.deter, self.stoch, self.min_std = agents, deter, stoch, min_std
        self.sym = symmetrize and agents == 2
        self.img_in = nn.Linear(n * (stoch + ACT), n * hidden)
        self.gru = GRUCell(n * hidden, n * deter)
        self.img_out = mlp([n * deter, n * hidden, 2 * n * stoch])
        self.obs_out = mlp([n * deter + n * embed, n * hidden, 2 * n * stoch])

    def _symmetric(self, inputs, f):
        if not self.sym:
            return f(*inputs)
        m = inputs[0].shape[0]
        outs = f(*[torch.cat([x, swap(x)], 0) for x in inputs])
        return [0.5 * (y[:m] + swap(y[m:])) for y in outs]

    def _ms(self, x):
        k = self.n * self.stoch
        return x[:, :k], F.softplus(x[:, k:]) + self.min_std

    def prior(self, s, a, h):
        def cell(s, a, h):
            if self.n == 2:
                ks = self.stoch
                x = torch.cat([s[:, :ks], a[:, :ACT], s[:, ks:], a[:, ACT:]], 1)
            else:
                x = torch.cat([s, a], 1)
            h2 = self.gru(F.elu(self.img_in(x)), h)
            m, sd = self._ms(self.img_out(h2))
            return [h2, m, sd]
        return self._symmetric([s, a, h], cell)

    def post(self, h, e):
        def cell(h, e):
            if self.n == 2:
                kd, ke = self.deter, e.shape[1] // 2
                x = torch.cat([h[:, :kd], e[:, :ke], h[:, kd:], e[:, ke:]], 1)
            else:
                x = torch.cat([h, e], 1)
            return list(self._ms(self.obs_out(x)))
        return self._symmetric([h, e], cell)

    def feats(self, h, s):
        if self.n == 1:
            return torch.cat([h, s], 1)
        kd, ks = self.deter, self.stoch
        return torch.cat([torch.cat([h[:, :kd], s[:, :ks]], 1), torch.cat([h[:, kd:], s[:, ks:]], 1)], 0)

    def to_cell(self, x):
        if self.n == 1:
            return x
        j = x.shape[0] // 2
        return torch.cat([x[:j], x[j:]], 1)


class Actor(nn.Module):
    """`ActorModel` (dlc/src/model.rs): a tanh-squashed Gaussian with mean scale·tanh(m/scale)."""

    def __init__(self, c):
        super().__init__()
        u = c['head_units']
        self.mlp = mlp([c['deter'] + c['stoch'], u, u, u, u, 2 * ACT])
        self.scale, self.min_std = c['action_mean_scale'], c['action_min_std']
        self.raw_init = math.log(math.exp(c['action_init_std']) - 1)

    def dist_raw(self, f):
        """(mean, std, raw = m/scale) of the pre-tanh Gaussian (`ActorModel::dist_raw`)."""
        x = self.mlp(f)
        raw = x[:, :ACT] / self.scale
        m = torch.tanh(raw) * self.scale
        s = F.softplus(x[:, ACT:] + self.raw_init) + self.min_std
        return m, s, raw

    def sample(self, f, eps):
        m, s, _ = self.dist_raw(f)
        return torch.tanh(m + s * eps)

    def mean(self, f):
        """Pre-tanh mean: scale·tanh(m/scale) (`ActorModel::dist`)."""
        return self.dist_raw(f)[0]

    def mode(self, f):
        """`ActorModel::mode`: tanh of the pre-tanh mean, in [-1, 1]^3."""
        return torch.tanh(self.mean(f))


def embed_size(c):
    """`DlcConfig::embed_size`: 8d·side² after the encoder's valid convs."""
    side = c['image_size']
    for k, s, _ in GEOMETRY[c['image_size']][0]:
        side = (side - k) // s + 1
    return 8 * c['cnn_depth'] * side * side


class WorldModel(nn.Module):
    """`WorldModel`: encoder, observer (`dlc` only), RSSM, decoder, reward head."""

    def __init__(self, c):
        super().__init__()
        enc_g, dec_g = GEOMETRY[c['image_size']]
        d = c['cnn_depth']
        self.encoder = Encoder(d, enc_g)
        self.observer = Encoder(d, enc_g) if c['method'] == 'dlc' else None
        n = 1 if c['method'] == 'individual' else 2
        self.rssm = Rssm(n, c['deter'], c['stoch'], c['rssm_hidden'], embed_size(c), c['min_std'], c['symmetrize'])
        feat, u = c['deter'] + c['stoch'], c['head_units']
        self.decoder = Decoder(feat, d, dec_g)
        self.reward = mlp([feat, u, u, 1])


class ValueModel(nn.Module):
    """`ValueModel { mlp }` (burn names its parameters `value.mlp.layers.K`)."""

    def __init__(self, c):
        super().__init__()
        feat, u = c['deter'] + c['stoch'], c['head_units']
        self.mlp = mlp([feat, u, u, u, 1])

    def forward(self, f):
        return self.mlp(f).squeeze(1)


class Nets(nn.Module):
    """The three parameter groups of `Nets`, each with its own optimizer: `world`, `value`, `actor`."""

    def __init__(self, c):
        super().__init__()
        self.world = WorldModel(c)
        self.value = ValueModel(c)
        self.actor = Actor(c)

    def groups(self):
        return [self.world, self.value, self.actor]


def kl_diag(qm, qs, pm, ps):
    return torch.log(ps) - torch.log(qs) + (qs ** 2 + (qm - pm) ** 2) / (2 * ps ** 2) - 0.5


def glorot(module):
    for m in module.modules():
        if isinstance(m, (nn.Linear, nn.Conv2d, nn.ConvTranspose2d)):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)


class Adam:
    """`dlc/src/optim.rs`: TF/Keras Adam (lr_t = lr·√(1−β₂ᵗ)/(1−β₁ᵗ), p ← p − lr_t·m/(√v + ε)) after
    clipping the group's gradients to global norm `clip` (g·clip/norm where norm > clip). torch's own
    Adam puts ε inside the bias correction, so it is not used."""

    def __init__(self, params, lr, eps, clip):
        self.params, self.lr, self.eps, self.clip = list(params), lr, eps, clip
        self.b1, self.b2, self.t = 0.9, 0.999, 0
        self.moments = {}

    def norm(self):
        gs = [p.grad for p in self.params if p.grad is not None]
        if not gs:
            return 0.0
        return math.sqrt(float(torch.stack([(g ** 2).sum() for g in gs]).sum()))

    @torch.no_grad()
    def step(self):
        """One step on every parameter with a gradient; returns the pre-clip global norm."""
        norm = self.norm()
        scale = self.clip / norm if math.isfinite(norm) and norm > self.clip else 1.0
        self.t += 1
        lr_t = self.lr * math.sqrt(1 - self.b2 ** self.t) / (1 - self.b1 ** self.t)
        for i, p in enumerate(self.params):
            if p.grad is None:
                continue
            g = p.grad * scale
            m, v = self.moments.get(i, (torch.zeros_like(p), torch.zeros_like(p)))
            m = m * self.b1 + g * (1 - self.b1)
            v = v * self.b2 + g ** 2 * (1 - self.b2)
            self.moments[i] = (m, v)
            p -= (m / (v.sqrt() + self.eps)) * lr_t
        return norm


def adams(nets, c):
    """The three optimizers of `Trainer::new`: world, value, actor."""
    lrs = [c['model_lr'], c['value_lr'], c['actor_lr']]
    return [Adam(g.parameters(), lr, c['adam_eps'], c['grad_clip']) for g, lr in zip(nets.groups(), lrs)]


def combos(c):
    return list(c['combo_weights']) if c['method'] == 'dlc' else [1.0]


def frozen(modules):
    """A context in which the modules' parameters record no gradient (imagination's frozen copies,
    `nets::frozen`): gradients still flow through them into their inputs."""
    class Frozen:
        def __enter__(self):
            self.saved = [(p, p.requires_grad) for m in modules for p in m.parameters()]
            for p, _ in self.saved:
                p.requires_grad_(False)

        def __exit__(self, *exc):
            for p, r in self.saved:
                p.requires_grad_(r)
    return Frozen()


def representation(nets, c, sh):
    """`Trainer::representation` on one shard: images [2, L, b, 3, S, S], actions [L, b, 2, 3],
    rewards [2, L, b], posterior noise [L, M, n·stoch]. Returns the per-combination image and
    reward losses, the KL per group, the reported losses and the start states of imagination."""
    w = nets.world
    rssm = w.rssm
    n = rssm.n
    L, b = sh['actions'].shape[0], sh['actions'].shape[1]
    S = sh['images'].shape[-1]
    X = 3 * S * S
    lb = L * b
    imgs = sh['images'].reshape(2 * lb, 3, S, S)
    emb = w.encoder(imgs)
    E = emb.shape[1]
    e1, e2 = emb[:lb].reshape(L, b, E), emb[lb:].reshape(L, b, E)
    acts = sh['actions'].reshape(L, b, 2 * ACT)
    weights = combos(c)
    nc = len(weights)
    if c['method'] == 'individual':
        cell_emb = torch.cat([e1, e2], 1)
        cell_act = acts.reshape(L, b, 2, ACT).transpose(1, 2).reshape(L, 2 * b, ACT)
    elif c['method'] == 'joint':
        cell_emb, cell_act = torch.cat([e1, e2], 2), acts
    else:
        pred = w.observer(imgs)
        # The observer on car 1's image predicts car 2's embedding, and vice versa.
        p2, p1 = pred[:lb].reshape(L, b, E), pred[lb:].reshape(L, b, E)
        cell_emb = torch.cat([torch.cat([e1, e1, p1], 1), torch.cat([e2, p2, e2], 1)], 2)
        cell_act = torch.cat([acts, acts, acts], 1)
    M = cell_emb.shape[1]
    eps = sh['noise.posterior']
    h = torch.zeros(M, n * c['deter'], dtype=eps.dtype)
    s = torch.zeros(M, n * c['stoch'], dtype=eps.dtype)
    hs, ss, qms, qss, pms, pss = [], [], [], [], [], []
    for t in range(L):
        h, pm, ps = rssm.prior(s, cell_act[t], h)
        qm, qs = rssm.post(h, cell_emb[t])
        s = qm + qs * eps[t]
        hs.append(h); ss.append(s); qms.append(qm); qss.append(qs); pms.append(pm); pss.append(ps)
    H_, S_ = torch.cat(hs), torch.cat(ss)
    kl_rows = kl_diag(torch.cat(qms), torch.cat(qss), torch.cat(pms), torch.cat(pss)).sum(1)
    g = nc if n == 2 else 2
    kl_g = kl_rows.reshape(L, g, b).mean(2).mean(0)
    kl_free = kl_g.clamp(min=c['free_nats'])
    feats = rssm.feats(H_, S_)
    dec = w.decoder(feats).reshape(feats.shape[0], X)
    rew = w.reward(feats).reshape(feats.shape[0])
    tgt = imgs.reshape(2, lb, X)
    tgt_rew = sh['rewards'].reshape(2, lb)
    if n == 2:
        dec5 = dec.reshape(2, L, nc, b * X)
        per_combo = ((dec5 - tgt.reshape(2, L, 1, b * X)) ** 2).sum(3).sum(1).sum(0) * (0.5 / lb)
        recs = [per_combo[ci] for ci in range(nc)]
        rew4 = rew.reshape(2, L, nc, b)
        rews = [((rew4[:, :, ci].reshape(2, lb) - tgt_rew) ** 2).sum() * (0.5 / lb) for ci in range(nc)]
        wsum = sum(weights)
        model_loss = sum(wt * (recs[ci] + rews[ci] + kl_free[ci] * c['kl_scale']) for ci, wt in enumerate(weights))
        image_loss = sum(recs[ci] * (wt / wsum) for ci, wt in enumerate(weights))
        reward_loss = sum(rews[ci] * (wt / wsum) for ci, wt in enumerate(weights))
        kl = (kl_g * torch.tensor([wt / wsum for wt in weights], dtype=kl_g.dtype)).sum()
        starts = [x.reshape(L, nc, b, -1)[:, 0].reshape(lb, -1) for x in (H_, S_)] if nc > 1 else [H_, S_]
    else:
        dc = dec.reshape(L, 2, b * X).transpose(0, 1).reshape(2, lb, X)
        recs = [((dc - tgt) ** 2).sum(2).sum() * (0.5 / lb)]
        rc = rew.reshape(L, 2, b).transpose(0, 1).reshape(2, lb)
        rews = [((rc - tgt_rew) ** 2).sum() * (0.5 / lb)]
        model_loss = recs[0] + rews[0] + kl_free.sum() * c['kl_scale']
        image_loss, reward_loss, kl = recs[0], rews[0], kl_g.sum()
        starts = [H_, S_]
    return dict(recs=recs, rews=rews, kl_groups=kl_g, model_loss=model_loss, image_loss=image_loss,
                reward_loss=reward_loss, kl=kl, image_loss_pred=(recs[1] + recs[2]) * 0.5 if nc == 3 else None,
                starts=starts)


def behaviour(nets, c, starts, eps_state, eps_action):
    """`Trainer::behaviour`: imagined self-play for H steps from detached starts through the frozen
    world model, λ-returns bootstrapped from the frozen value model, actor and value losses."""
    w, value, actor = nets.world, nets.value, nets.actor
    rssm = w.rssm
    H = c['horizon']
    h, s = starts[0].detach(), starts[1].detach()
    feats, raws, ents = [], [], []
    with frozen([w, value]):
        for k in range(H):
            f = rssm.feats(h, s)
            m, sd, raw = actor.dist_raw(f)
            u = m + sd * eps_action[k]
            if c.get('actor_entropy', 0.0) > 0:
                log_det = ((-u + math.log(2.0)) - F.softplus(u * -2.0)) * 2.0
                ents.append((torch.log(sd) + (eps_action[k] ** 2 * 0.5 + 0.5 * math.log(2 * math.pi)) + log_det)
                            .sum(1, keepdim=True))
            raws.append(raw)
            h, pm, ps = rssm.prior(s, rssm.to_cell(torch.tanh(u)), h)
            s = pm + ps * eps_state[k]
            feats.append(rssm.feats(h, s))
        allf = torch.cat(feats)
        R = allf.shape[0] // H
        r = w.reward(allf).reshape(H, R)
        # Bootstraps: the slow copy equals the live model at a refresh, and constants either way.
        v = value(allf).reshape(H, R)
    gam, lam = c['gamma'], c['lambda']
    rets = [r[H - 2] + v[H - 1] * gam]
    for k in range(H - 3, -1, -1):
        nxt = v[k + 1] * (1 - lam) + rets[-1] * lam
        rets.append(r[k] + nxt * gam)
    rets.reverse()
    n_ret = H - 1
    v_live = value(allf.detach()).reshape(H, R)
    actor_terms = torch.stack([ret.mean() * gam ** k for k, ret in enumerate(rets)])
    value_terms = torch.stack([((v_live[k] - ret.detach()) ** 2).mean() * (0.5 * gam ** k)
                               for k, ret in enumerate(rets)])
    actor_loss = actor_terms.sum() * (-1.0 / n_ret)
    if c.get('action_mean_reg', 0.0) > 0:
        actor_loss = actor_loss + (torch.cat(raws) ** 2).mean() * c['action_mean_reg']
    if c.get('actor_entropy', 0.0) > 0:
        actor_loss = actor_loss - torch.cat(ents).mean() * c['actor_entropy']
    value_loss = value_terms.sum() * (1.0 / n_ret)
    return dict(actor_loss=actor_loss, value_loss=value_loss, imag_reward=r.detach().mean())


def masked_model_loss(c, rep, active):
    """`Trainer::masked_model_loss`: the model loss with the free-nats clamp decided outside (on the
    whole batch's KL): group g's KL term where `active[g]`, none where the clamp holds it constant."""
    kl = rep['kl_groups'] * torch.tensor([float(a) for a in active], dtype=rep['kl_groups'].dtype)
    if c['method'] != 'individual':
        return sum(wt * (rep['recs'][ci] + rep['rews'][ci] + kl[ci] * c['kl_scale'])
                   for ci, wt in enumerate(combos(c)))
    return rep['recs'][0] + rep['rews'][0] + kl.sum() * c['kl_scale']


LOSSES = ['model_loss', 'image_loss', 'reward_loss', 'kl', 'image_loss_pred', 'actor_loss', 'value_loss',
          'imag_reward']


def train_step(nets, c, shards, opts, steps_before):
    """`Trainer::train_step` on a batch given as shards (dicts of tensors, `representation`'s keys
    plus `noise.state` and `noise.action`): one graph for every shard's losses, each weighted by its
    share of the sequences, the free-nats clamp decided on the whole batch, one backward pass, then
    the three Adams (the actor's skipped during `actor_warmup`). Returns the reported metrics (the
    names of train.csv) as floats; the gradients stay in the parameters' `.grad`."""
    sizes = [sh['actions'].shape[1] for sh in shards]
    fracs = [b / sum(sizes) for b in sizes]
    reps, behs = [], []
    for sh in shards:
        rep = representation(nets, c, sh)
        reps.append(rep)
        behs.append(behaviour(nets, c, rep['starts'], sh['noise.state'], sh['noise.action']))
    kl_groups = [sum(fr * float(x) for fr, x in zip(fracs, xs)) for xs in zip(*[r['kl_groups'].detach() for r in reps])]
    active = [x > c['free_nats'] for x in kl_groups]
    total = 0
    for fr, rep, beh in zip(fracs, reps, behs):
        part = masked_model_loss(c, rep, active) + beh['actor_loss'] + beh['value_loss']
        total = total + (part * fr if len(shards) > 1 else part)
    for p in nets.parameters():
        p.grad = None
    total.backward()

    def mean(key, src):
        return sum(fr * (0.0 if d[key] is None else float(d[key].detach())) for fr, d in zip(fracs, src))

    out = {k: mean(k, reps) for k in ['image_loss', 'reward_loss', 'kl', 'image_loss_pred']}
    out.update({k: mean(k, behs) for k in ['actor_loss', 'value_loss', 'imag_reward']})
    if len(shards) == 1:
        out['model_loss'] = float(reps[0]['model_loss'].detach())
    else:
        # `Trainer::model_loss_value`: the parts' shard-weighted means with the whole batch's clamp.
        def part(f):
            return sum(fr * f(r) for fr, r in zip(fracs, reps))
        klt = [c['kl_scale'] * max(x, c['free_nats']) for x in kl_groups]
        if c['method'] != 'individual':
            out['model_loss'] = sum(wt * (part(lambda r: float(r['recs'][ci].detach() + r['rews'][ci].detach())) + klt[ci])
                                    for ci, wt in enumerate(combos(c)))
        else:
            out['model_loss'] = part(lambda r: float(r['recs'][0].detach() + r['rews'][0].detach())) + sum(klt)
    world, value, actor = opts
    out['model_grad_norm'] = world.step()
    out['value_grad_norm'] = value.step()
    out['actor_grad_norm'] = actor.norm() if steps_before < c.get('actor_warmup', 0) else actor.step()
    return out


def synthetic_shard(c, method):
    """A batch of random frames, actions, rewards and torch noise for the timing mode."""
    S, B, L, H = c['image_size'], c['batch'], c['seq_len'], c['horizon']
    n = 1 if method == 'individual' else 2
    ks = n * c['stoch']
    M = (3 if method == 'dlc' else 1) * B if n == 2 else 2 * B
    cells = L * (B if n == 2 else 2 * B)
    return {'images': torch.rand(2, L, B, 3, S, S) - 0.5, 'actions': torch.rand(L, B, 2, ACT) * 2 - 1,
            'rewards': torch.randn(2, L, B), 'noise.posterior': torch.randn(L, M, ks),
            'noise.state': torch.randn(H, cells, ks), 'noise.action': torch.randn(H, n * cells, ACT)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--method', default='dlc', choices=['individual', 'joint', 'dlc'])
    ap.add_argument('--preset', default='quick', choices=list(PRESETS))
    ap.add_argument('--config', help='a config.json written by `harness train` (overrides method/preset)')
    ap.add_argument('--threads', type=int, default=2)
    ap.add_argument('--steps', type=int, default=5)
    ap.add_argument('--device', default='cpu',
                    help='cpu (default), or cuda / cuda:N: the same step on a CUDA GPU (scripts/gpu/check.sh)')
    ap.add_argument('--count-flops', action='store_true',
                    help='also count one step\'s matrix-product FLOPs with torch\'s FlopCounterMode (the JSON\'s '
                         '`flops`; harness bench-train counts them from the shapes)')
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cuda = args.device.startswith('cuda')
    if cuda and not torch.cuda.is_available():
        sys.exit(f'--device {args.device}: this torch {torch.__version__} sees no CUDA GPU '
                 f'(torch.cuda.is_available() is False)')
    if args.device != 'cpu':
        # Every module and tensor below is made on the device.
        torch.set_default_device(args.device)
    if args.config:
        c = json.load(open(args.config))
        method = c['method']
    else:
        c, method = dict(PRESETS[args.preset], method=args.method), args.method
    nets = Nets(c)
    glorot(nets)
    opts = adams(nets, c)
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    times = []
    for i in range(args.steps + 1):
        shard = synthetic_shard(c, method)
        sync()
        t0 = time.perf_counter()
        ml = train_step(nets, c, [shard], opts, steps_before=i)['model_loss']
        sync()
        dt = time.perf_counter() - t0
        print(f'step {i}: {dt:.3f}s model_loss {ml:.2f}', flush=True)
        if i > 0:
            times.append(dt)
    out = dict(impl='pytorch', torch=torch.__version__, method=method, image_size=c['image_size'],
               batch=c['batch'], seq_len=c['seq_len'], horizon=c['horizon'], threads=args.threads,
               device=args.device, train_step_s=statistics.median(times), train_step_min_s=min(times),
               peak_mib=peak_mib(cuda))
    if args.count_flops:
        from torch.utils.flop_counter import FlopCounterMode
        counter = FlopCounterMode(display=False)
        with counter:
            train_step(nets, c, [synthetic_shard(c, method)], opts, steps_before=args.steps + 1)
        out['flops'] = counter.get_total_flops()
    print(json.dumps(out))


def peak_mib(cuda):
    """Peak memory: the CUDA caching allocator's on a GPU, the process's maximum RSS on the CPU."""
    if cuda:
        return torch.cuda.max_memory_allocated() / 2**20
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


if __name__ == '__main__':
    main()
