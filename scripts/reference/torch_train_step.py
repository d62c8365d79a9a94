#!/usr/bin/env python3
"""PyTorch reference of one DLC train step: the same networks and losses as `dlc/` (docs/dlc.md, sections
networks, representation learning and behaviour learning), to time the Rust/burn train step against
PyTorch on the same CPU and thread count. Run by hand, not by CI:

    pip install torch --index-url <a CPU wheel index>   # or any torch >= 2.0
    python3 scripts/reference/torch_train_step.py --method dlc --preset quick --threads 2 --steps 5
    python3 scripts/reference/torch_train_step.py --config results/runs/X/config.json

and compare with `harness bench-train --method dlc --preset quick --json` (or
`cargo run --release -p mcr-dlc --example bench -- dlc quick 5`). It prints one JSON line with the
median seconds per train step. Inputs are synthetic (random frames), as in the Rust benchmark: the
timing does not depend on pixel values. Layouts mirror the Rust code so the two can be read side by
side: joint cells hold agent halves side by side, features are agent-major, the joint cell is run in
both agent orders and averaged; imagination uses frozen copies so each optimizer sees only its loss.
Presets below mirror `dlc/src/config.rs`; `--config` reads the exact config a run wrote.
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
             lambda_=0.95, model_lr=6e-4, value_lr=6e-4, actor_lr=8e-5, adam_eps=1e-7, grad_clip=100.0,
             action_mean_scale=5.0, action_init_std=5.0, action_min_std=1e-4, batch=50, seq_len=50)
QUICK = dict(PAPER, image_size=32, cnn_depth=8, deter=64, stoch=16, rssm_hidden=64, head_units=64, horizon=10,
             batch=12, seq_len=16, model_lr=1e-3, value_lr=1e-3, action_init_std=1.0)
SMOKE = dict(PAPER, image_size=32, cnn_depth=4, deter=16, stoch=4, rssm_hidden=16, head_units=16, horizon=4,
             batch=3, seq_len=6)
PRESETS = dict(paper=PAPER, quick=QUICK, smoke=SMOKE)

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
    def __init__(self, c):
        super().__init__()
        u = c['head_units']
        self.mlp = mlp([c['deter'] + c['stoch'], u, u, u, u, 2 * ACT])
        self.scale, self.min_std = c['action_mean_scale'], c['action_min_std']
        self.raw_init = math.log(math.exp(c['action_init_std']) - 1)

    def sample(self, f, eps):
        x = self.mlp(f)
        m = self.scale * torch.tanh(x[:, :ACT] / self.scale)
        s = F.softplus(x[:, ACT:] + self.raw_init) + self.min_std
        return torch.tanh(m + s * eps)


def kl_diag(qm, qs, pm, ps):
    return torch.log(ps) - torch.log(qs) + (qs ** 2 + (qm - pm) ** 2) / (2 * ps ** 2) - 0.5


def glorot(module):
    for m in module.modules():
        if isinstance(m, (nn.Linear, nn.Conv2d, nn.ConvTranspose2d)):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)


def clip_and_step(opt, params, clip):
    torch.nn.utils.clip_grad_norm_(params, clip)  # global norm, like dlc/src/optim.rs
    opt.step()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--method', default='dlc', choices=['individual', 'joint', 'dlc'])
    ap.add_argument('--preset', default='quick', choices=list(PRESETS))
    ap.add_argument('--config', help='a config.json written by `harness train` (overrides method/preset)')
    ap.add_argument('--threads', type=int, default=2)
    ap.add_argument('--steps', type=int, default=5)
    ap.add_argument('--device', default='cpu',
                    help='cpu (default), or cuda / cuda:N: the same step on a CUDA GPU (scripts/gpu/check.sh)')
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
        c['lambda_'] = c.pop('lambda')
        method = c['method']
    else:
        c, method = dict(PRESETS[args.preset]), args.method
    S, d, B, L, H = c['image_size'], c['cnn_depth'], c['batch'], c['seq_len'], c['horizon']
    n = 1 if method == 'individual' else 2
    enc_g, dec_g = GEOMETRY[S]
    side = S
    for k, s, _ in enc_g:
        side = (side - k) // s + 1
    E = 8 * d * side * side
    Fd = c['deter'] + c['stoch']
    u = c['head_units']
    encoder = Encoder(d, enc_g)
    observer = Encoder(d, enc_g) if method == 'dlc' else None
    rssm = Rssm(n, c['deter'], c['stoch'], c['rssm_hidden'], E, c['min_std'], c['symmetrize'])
    decoder = Decoder(Fd, d, dec_g)
    reward = mlp([Fd, u, u, 1])
    value = mlp([Fd, u, u, u, 1])
    actor = Actor(c)
    world = nn.ModuleList([m for m in [encoder, observer, rssm, decoder, reward] if m is not None])
    for m in [world, value, actor]:
        glorot(m)
    opts = [torch.optim.Adam(m.parameters(), lr=lr, eps=c['adam_eps'])
            for m, lr in [(world, c['model_lr']), (value, c['value_lr']), (actor, c['actor_lr'])]]
    weights = c['combo_weights'] if method == 'dlc' else [1.0]
    nc = len(weights)

    def train_step():
        imgs = torch.rand(2 * L * B, 3, S, S) - 0.5  # rows (agent, t, b)
        acts = torch.rand(L, B, 2 * ACT) * 2 - 1
        rews = torch.randn(2, L * B)
        emb = encoder(imgs)
        e1, e2 = emb[:L * B].view(L, B, E), emb[L * B:].view(L, B, E)
        if method == 'individual':
            cell_emb = torch.cat([e1, e2], 1)
            cell_act = acts.view(L, B, 2, ACT).transpose(1, 2).reshape(L, 2 * B, ACT)
        elif method == 'joint':
            cell_emb, cell_act = torch.cat([e1, e2], 2), acts
        else:
            pred = observer(imgs)
            p2, p1 = pred[:L * B].view(L, B, E), pred[L * B:].view(L, B, E)
            cell_emb = torch.cat([torch.cat([e1, e1, p1], 1), torch.cat([e2, p2, e2], 1)], 2)
            cell_act = torch.cat([acts, acts, acts], 1)
        M = cell_emb.shape[1]
        ks = n * c['stoch']
        h = torch.zeros(M, n * c['deter'])
        s = torch.zeros(M, ks)
        hs, ss, qms, qss, pms, pss = [], [], [], [], [], []
        for t in range(L):
            h, pm, ps = rssm.prior(s, cell_act[t], h)
            qm, qs = rssm.post(h, cell_emb[t])
            s = qm + qs * torch.randn_like(qm)
            hs.append(h); ss.append(s); qms.append(qm); qss.append(qs); pms.append(pm); pss.append(ps)
        H_, S_ = torch.cat(hs), torch.cat(ss)
        kl_rows = kl_diag(torch.cat(qms), torch.cat(qss), torch.cat(pms), torch.cat(pss)).sum(1)
        g = nc if n == 2 else 2
        kl_g = kl_rows.view(L, g, B).mean((0, 2))
        kl_free = kl_g.clamp(min=c['free_nats'])
        feats = rssm.feats(H_, S_)
        dec = decoder(feats).flatten(1)
        rew = reward(feats).squeeze(1)
        X = 3 * S * S
        tgt = imgs.view(2, L * B, X)
        if n == 2:
            dec5, rew4 = dec.view(2, L, nc, B, X), rew.view(2, L, nc, B)
            loss = 0
            for ci, w in enumerate(weights):
                rec = 0.5 * ((dec5[:, :, ci].reshape(2, L * B, X) - tgt) ** 2).sum() / (L * B)
                rl = 0.5 * ((rew4[:, :, ci].reshape(2, L * B) - rews) ** 2).sum() / (L * B)
                loss = loss + w * (rec + rl + c['kl_scale'] * kl_free[ci])
            starts = [x.view(L, nc, B, -1)[:, 0].reshape(L * B, -1) for x in (H_, S_)]
        else:
            rec = 0.5 * ((dec.view(L, 2, B, X).transpose(0, 1).reshape(2, L * B, X) - tgt) ** 2).sum() / (L * B)
            rl = 0.5 * ((rew.view(L, 2, B).transpose(0, 1).reshape(2, L * B) - rews) ** 2).sum() / (L * B)
            loss = rec + rl + c['kl_scale'] * kl_free.sum()
            starts = [H_, S_]
        model_loss = loss
        # Behaviour: frozen world/value for the actor's objective (no grads reach them).
        for p in list(world.parameters()) + list(value.parameters()):
            p.requires_grad_(False)
        h, s = starts[0].detach(), starts[1].detach()
        feats_im = []
        for _ in range(H):
            f = rssm.feats(h, s)
            a = actor.sample(f, torch.randn(f.shape[0], ACT))
            h, m, sd = rssm.prior(s, rssm.to_cell(a), h)
            s = m + sd * torch.randn_like(m)
            feats_im.append(rssm.feats(h, s))
        allf = torch.cat(feats_im)
        R = allf.shape[0] // H
        r = reward(allf).view(H, R)
        v = value(allf).view(H, R)
        for p in list(world.parameters()) + list(value.parameters()):
            p.requires_grad_(True)
        gam, lam = c['gamma'], c['lambda_']
        rets = [r[H - 2] + gam * v[H - 1]]
        for k in range(H - 3, -1, -1):
            rets.append(r[k] + gam * ((1 - lam) * v[k + 1] + lam * rets[-1]))
        rets = torch.stack(rets[::-1])
        w = torch.tensor([gam ** k for k in range(H - 1)]).unsqueeze(1)
        actor_loss = -(w * rets).mean()
        v_live = value(allf.detach()).view(H, R)[:H - 1]
        value_loss = (w * 0.5 * (v_live - rets.detach()) ** 2).mean()
        for o in opts:
            o.zero_grad(set_to_none=True)
        (model_loss + actor_loss + value_loss).backward()
        for o, m in zip(opts, [world, value, actor]):
            clip_and_step(o, list(m.parameters()), c['grad_clip'])
        return float(model_loss)

    sync = torch.cuda.synchronize if cuda else (lambda: None)
    times = []
    for i in range(args.steps + 1):
        sync()
        t0 = time.perf_counter()
        ml = train_step()
        sync()
        dt = time.perf_counter() - t0
        print(f'step {i}: {dt:.3f}s model_loss {ml:.2f}', flush=True)
        if i > 0:
            times.append(dt)
    print(json.dumps(dict(impl='pytorch', torch=torch.__version__, method=method, image_size=S, batch=B, seq_len=L,
                          horizon=H, threads=args.threads, device=args.device,
                          train_step_s=statistics.median(times), train_step_min_s=min(times),
                          peak_mib=peak_mib(cuda))))


def peak_mib(cuda):
    """Peak memory: the CUDA caching allocator's on a GPU, the process's maximum RSS on the CPU."""
    if cuda:
        return torch.cuda.max_memory_allocated() / 2**20
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


if __name__ == '__main__':
    main()
