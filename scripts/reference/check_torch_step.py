#!/usr/bin/env python3
"""Checks burn's train step against PyTorch's (`torch_train_step.py`): from the same weights, batch
and noise, one step of each method must give the same losses, gradients and updated parameters
(docs/dlc.md#checking-the-train-step).

For each method, `harness step-case --method M --preset P --set actor_warmup=0 --out DIR/M` writes
one burn train step's weights before and after, its batch shards and the standard normals each
shard's pass drew, the summed gradients and the reported losses. This script loads the weights into
the PyTorch networks (`torch_policy.load`), runs `torch_train_step.train_step` on the same shards and
noise, and compares, each with relative error ||burn − torch|| / ||torch|| (a loss: |burn − torch| /
max(|torch|, 1)):
  - the eight losses train.csv reports and the three gradient norms,
  - every parameter's gradient,
  - every updated parameter;
all within --tol (1e-4). Where f32 rounding alone moves a tensor more than that (PyTorch's own f32
and float64 steps differ by more: cancellation in a small gradient, which Adam's first step turns
into a large relative change of that element), the bound is twice that drift; such tensors are
listed in the line's `over_tol`, with both figures.
`actor_warmup=0` so that all three optimizers step (the presets hold the actor still for their
first steps). The same step in float64 is the yardstick for f32 rounding: each line also reports
how far torch's own f32 step lies from it (the `*_f32_vs_f64_*` fields). `--fault NAME` breaks the torch step on purpose (the
check must then fail; CI's self-test runs one). Exit status 1 on any failure.

    python3 scripts/reference/check_torch_step.py                       # quick, all three methods
    python3 scripts/reference/check_torch_step.py --preset smoke --methods dlc --harness target/debug/harness
    python3 scripts/reference/check_torch_step.py --set simd_math=true     # burn's vector exp, sigmoid, tanh

Needs torch and numpy (and reads safetensors directly, or with the `safetensors` package).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_policy  # noqa: E402
import torch_train_step as tts  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..')
METRICS = tts.LOSSES + ['model_grad_norm', 'value_grad_norm', 'actor_grad_norm']
# Deliberate faults (--fault): each changes what the torch step computes, so the check must fail.
FAULTS = {
    'lambda': 'λ of the returns 0.9 instead of the config\'s',
    'symmetrize': 'the joint cell run in one agent order only',
    'noise': 'torch\'s own noise instead of burn\'s draws',
    'adam-eps': 'torch.optim.Adam\'s ε placement instead of Keras\'',
}


def harness_path(arg):
    if arg:
        return arg
    if os.environ.get('MCR_HARNESS'):
        return os.environ['MCR_HARNESS']
    target = os.environ.get('CARGO_TARGET_DIR', os.path.join(ROOT, 'target'))
    return os.path.join(target, 'debug', 'harness')


def tensors(path, dtype):
    """{name: torch tensor} of a safetensors file written by the harness."""
    _, ts = torch_policy.read_safetensors(path)
    return {k: torch.from_numpy(np.asarray(v).reshape(shape).copy()).to(dtype) for k, (_, shape, v) in ts.items()}


def burn_named(nets):
    """{burn name: (torch parameter, is a dense weight)}."""
    return {name: (p, dense) for name, p, dense in torch_policy.burn_params(nets)}


def as_burn(p, dense):
    """A torch parameter (or its gradient) in burn's layout (a dense weight is [in, out])."""
    return p.t() if dense else p


def rel(a, b):
    """||a − b|| / ||b|| in float64 (0 where both are zero)."""
    a, b = a.double(), b.double()
    d, n = float((a - b).norm()), float(b.norm())
    return d / n if n > 0 else (0.0 if d == 0 else math.inf)


def torch_step(case_dir, c, shard_sizes, dtype, fault):
    """The torch step on the case's weights, shards and noise: (metrics, {name: (updated param,
    grad)} in burn's layout)."""
    c = dict(c)
    _, nets = torch_policy.load(os.path.join(case_dir, 'before.safetensors'))
    nets.to(dtype)
    nets.train()
    inputs = tensors(os.path.join(case_dir, 'inputs.safetensors'), dtype)
    shards = []
    for s in range(len(shard_sizes)):
        sh = {k[len(f'shard{s}.'):]: v for k, v in inputs.items() if k.startswith(f'shard{s}.')}
        if fault == 'noise':
            sh = {k: (torch.randn_like(v) if k.startswith('noise.') else v) for k, v in sh.items()}
        shards.append(sh)
    if fault == 'lambda':
        c['lambda'] = 0.9
    if fault == 'symmetrize':
        nets.world.rssm.sym = False
    opts = tts.adams(nets, c)
    if fault == 'adam-eps':
        for o in opts:
            o.eps = o.eps * math.sqrt(1 - o.b2)  # torch's ε, outside the bias-corrected √v̂
    metrics = tts.train_step(nets, c, shards, opts, steps_before=0)
    named = burn_named(nets)
    return metrics, {name: (as_burn(p.detach(), dense), None if p.grad is None else as_burn(p.grad, dense))
                     for name, (p, dense) in named.items()}


def check(method, args, harness, tmp):
    case_dir = os.path.join(tmp, method)
    cmd = [harness, 'step-case', '--method', method, '--preset', args.preset, '--seed', str(args.seed),
           '--set', 'actor_warmup=0', '--out', case_dir] + [a for kv in args.set for a in ('--set', kv)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    burn_s = time.perf_counter() - t0
    case = json.load(open(os.path.join(case_dir, 'case.json')))
    c = case['config']
    after = tensors(os.path.join(case_dir, 'after.safetensors'), torch.float32)
    grads = tensors(os.path.join(case_dir, 'grads.safetensors'), torch.float32)
    t0 = time.perf_counter()
    m32, p32 = torch_step(case_dir, c, case['shards'], torch.float32, args.fault)
    m64, p64 = torch_step(case_dir, c, case['shards'], torch.float64, args.fault)
    torch_s = time.perf_counter() - t0
    burn_m = dict(case['metrics'])

    def loss_rel(a, b):
        return abs(a - b) / max(abs(b), 1.0)

    worst, over = {}, []

    def compare(kind, name, err, drift):
        """burn's error against torch f32 and torch's own f32-vs-f64 drift on one value or tensor:
        `err` must be within --tol, or within twice the drift where f32 rounding alone moves the
        result more than that (an ill-conditioned tensor)."""
        for k, v in ((kind, err), (f'{kind}_f32_vs_f64', drift)):
            if k not in worst or v > worst[k][1]:
                worst[k] = (name, v)
        if err > args.tol:
            over.append(dict(kind=kind, name=name, rel=err, torch_f32_vs_f64=drift,
                             ok=err <= 2 * drift))

    for k in METRICS:
        compare('loss', k, loss_rel(burn_m[k], m32[k]), loss_rel(m32[k], m64[k]))
    missing = sorted(set(p32) ^ set(after))
    for name, (p, g) in p32.items():
        if name not in after:
            continue
        compare('param', name, rel(after[name], p), rel(p, p64[name][0]))
        if (g is None) != (name not in grads):
            missing.append(f'gradient of {name}')
        elif g is not None:
            compare('grad', name, rel(grads[name], g), rel(g, p64[name][1]))
    ok = not missing and all(o['ok'] for o in over)
    line = dict(method=method, preset=args.preset, seed=args.seed, ok=ok, fault=args.fault, shards=case['shards'],
                tol=args.tol, missing=missing, over_tol=over)
    for kind, (name, value) in worst.items():
        line[f'{kind}_max_rel'] = value
        line[f'{kind}_worst'] = name
    line.update(model_loss=dict(burn=burn_m['model_loss'], torch=m32['model_loss']),
                burn_s=round(burn_s, 2), torch_s=round(torch_s, 2))
    return line


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--harness', help='the harness binary (default: $MCR_HARNESS, else target/debug/harness)')
    ap.add_argument('--preset', default='quick', choices=list(tts.PRESETS))
    ap.add_argument('--methods', nargs='+', default=['individual', 'joint', 'dlc'])
    ap.add_argument('--seed', type=int, default=0, help='the case\'s master seed: weights, batch and noise (default 0)')
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='a config override for the burn step (repeatable), e.g. simd_math=true')
    ap.add_argument('--tol', type=float, default=1e-4,
                    help='max relative error of every loss, gradient and updated parameter (default 1e-4)')
    ap.add_argument('--fault', choices=sorted(FAULTS), help='break the torch step on purpose: ' +
                    '; '.join(f'{k}: {v}' for k, v in FAULTS.items()))
    ap.add_argument('--threads', type=int, default=1, help='torch threads (default 1)')
    ap.add_argument('--keep', help='write the step cases into this directory instead of a temporary one')
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    harness = harness_path(args.harness)
    if not os.access(harness, os.X_OK):
        sys.exit(f'error: no harness binary at {harness} (build it with `cargo build -p harness`, or pass --harness)')
    failed = False
    with tempfile.TemporaryDirectory(prefix='check-torch-step-') as tmp:
        for method in args.methods:
            line = check(method, args, harness, args.keep or tmp)
            failed |= not line['ok']
            print(json.dumps(line), flush=True)
    sys.exit(1 if failed else 0)


if __name__ == '__main__':
    main()
