#!/usr/bin/env python3
"""A trained DLC agent in PyTorch, from its weights file alone (`docs/dlc.md#weights-files`).

Loads `FILE.safetensors` (written by `harness export` or beside each stage checkpoint) into the
PyTorch networks of `torch_train_step.py`, built from the config the file carries, and acts as
`Racer::act` does in evaluation mode for one car (`dlc/src/agent.rs`, `docs/dlc.md#acting`):
posterior mean, action mode tanh(mean), env action by the config's action map.

    python3 scripts/reference/torch_policy.py FILE.safetensors            # one JSON line: what the file is
    python3 scripts/reference/torch_policy.py FILE.safetensors --observations OBS.npz   # one JSON line per step

As a library: `TorchPolicy(path)`, then per race `reset()` and per step
`act(own_frame, opponent_frame=None, opponent_prev_env_action=None) -> (mean, env_action)`.
`scripts/reference/check_torch_policy.py` compares it with burn's `checkpoint:FILE` agent.

Observations file (`--observations`), a numpy `.npz` with T steps of one car:
  own                   uint8 [T, 96, 96, 3]  the car's own frame at each step (env observation; a
                                              frame already at the network's image size also works)
  opponent              uint8 [T, 96, 96, 3]  optional: the opponent's frame (read by `joint` only)
  opponent_prev_action  float [T, 3]          optional: the env action (steer, gas, brake) the
                                              opponent took at the previous step, zeros at a race's
                                              first step (read by `joint` only)
  reset                 bool  [T]             optional: True where a new race starts (the filter is
                                              reset before acting); default: only at step 0
Other keys are ignored. Without `opponent`, `joint` sees its own frame and a zero action in the
opponent slot, as `Racer::act` does for a car racing alone. Each output line is
{"step": t, "mean": [3 floats, policy space [-1, 1]], "env_action": [steer, gas, brake]}.

Name and layout conventions (the file is burn's): a burn `Mlp { layers: Vec<Linear> }` is an
`nn.Sequential` of Linear and ELU here, so burn's `layers.K` is the K-th Linear of the Sequential
(index 2K); the GRU's `input`/`hidden` are `inp`/`hid` here; dense weights are stored [in, out] and
transposed into `nn.Linear`'s [out, in]; conv and transposed-conv weights load as they are.
"""
import argparse
import json
import os
import struct
import sys

import numpy as np
import torch
import torch.nn as nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_train_step as tts  # noqa: E402  (the shared PyTorch networks)

META_KEY = 'mcr_dlc'
FORMAT = 'mcr-dlc-weights-1'
ENV_SIZE = 96
ACT = tts.ACT


class WeightsError(ValueError):
    """A weights file that cannot be loaded; the message names the file and the tensor."""


# ---- networks: the groups of dlc/src/model.rs (torch_train_step.py), named as burn names them ----

Actor, WorldModel, ValueModel, Nets, embed_size = tts.Actor, tts.WorldModel, tts.ValueModel, tts.Nets, tts.embed_size


def burn_params(m, path=''):
    """(burn name, torch parameter, is a dense weight) for every parameter of `m`, named as
    `dlc/src/weights.rs` names it."""
    join = (lambda name: f'{path}.{name}') if path else (lambda name: name)
    if isinstance(m, nn.Linear):
        yield join('weight'), m.weight, True
        yield join('bias'), m.bias, False
    elif isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
        yield join('weight'), m.weight, False
        yield join('bias'), m.bias, False
    elif isinstance(m, nn.Sequential):
        # burn's Mlp { layers: Vec<Linear> }: the ELUs between the Linears have no parameters.
        linears = [x for x in m if isinstance(x, nn.Linear)]
        for k, lin in enumerate(linears):
            yield from burn_params(lin, join(f'layers.{k}'))
    elif isinstance(m, tts.GRUCell):
        yield from burn_params(m.inp, join('input'))
        yield from burn_params(m.hid, join('hidden'))
    else:
        for name, child in m.named_children():
            yield from burn_params(child, join(name))


def burn_shape(p, dense):
    """The shape burn stores for torch parameter `p`: a dense weight is [in, out]."""
    return list(p.shape[::-1]) if dense else list(p.shape)


# ---- the file ----

def parse_safetensors(path):
    """(metadata dict, {name: (dtype string, shape, float32 array or None)}) of a safetensors file,
    parsed directly: an 8-byte little-endian header length, the JSON header (with `__metadata__`),
    then the raw little-endian tensor bytes at each header entry's `data_offsets`."""
    with open(path, 'rb') as f:
        data = f.read()
    try:
        (n,) = struct.unpack('<Q', data[:8])
        header = json.loads(data[8:8 + n])
    except (struct.error, ValueError) as e:
        raise WeightsError(f'{path}: not a valid safetensors file ({e})') from None
    meta = header.pop('__metadata__', None) or {}
    tensors = {}
    for name, info in header.items():
        lo, hi = info['data_offsets']
        raw = data[8 + n + lo:8 + n + hi]
        vals = np.frombuffer(raw, '<f4').copy() if info['dtype'] == 'F32' else None
        tensors[name] = (info['dtype'], list(info['shape']), vals)
    return meta, tensors


def read_safetensors(path):
    """As `parse_safetensors`, by the `safetensors` package when it is installed."""
    try:
        from safetensors import SafetensorError, safe_open
    except ImportError:
        return parse_safetensors(path)
    try:
        with safe_open(path, framework='np') as f:
            meta = f.metadata() or {}
            tensors = {}
            for name in f.keys():
                a = f.get_tensor(name)
                dtype = {'float32': 'F32', 'float64': 'F64', 'float16': 'F16'}.get(a.dtype.name, a.dtype.name.upper())
                tensors[name] = (dtype, list(a.shape), a.reshape(-1) if dtype == 'F32' else None)
    except SafetensorError as e:
        raise WeightsError(f'{path}: not a valid safetensors file ({e})') from None
    return meta, tensors


def load(path):
    """(metadata of the file: format, races_done, train_steps, config; Nets filled from it).

    As `weights::load`: the config is the file's own, every parameter of that config's networks
    is taken from the tensor of its name, and a missing tensor, a tensor of another shape or dtype,
    or a tensor the model does not have is a WeightsError naming the tensor and the expected shape."""
    meta, tensors = read_safetensors(path)
    if META_KEY not in meta:
        raise WeightsError(f'{path}: no `{META_KEY}` metadata: not an mcr-bench weights file '
                           '(write one with `harness export --checkpoint DIR@N --out FILE.safetensors`)')
    info = json.loads(meta[META_KEY])
    if info.get('format') != FORMAT:
        raise WeightsError(f'{path}: weights format {info.get("format")!r}, this version reads {FORMAT!r}')
    c = info['config']
    if c['image_size'] not in tts.GEOMETRY:
        raise WeightsError(f'{path}: image_size must be 96 or 32 (got {c["image_size"]})')
    nets = Nets(c)
    what = f'(a {c["method"]} model of preset {c.get("preset")})'
    seen = set()
    n_params = 0
    with torch.no_grad():
        for name, p, dense in burn_params(nets):
            n_params += 1
            want = burn_shape(p, dense)
            if name not in tensors:
                raise WeightsError(f'{path}: tensor {name} is missing (expected shape {want}) {what}')
            dtype, shape, vals = tensors[name]
            if dtype != 'F32':
                raise WeightsError(f'{path}: tensor {name} is {dtype}, expected F32 {what}')
            if shape != want:
                raise WeightsError(f'{path}: tensor {name} has shape {shape}, the model of its config '
                                   f'expects {want} {what}')
            t = torch.from_numpy(vals.reshape(shape))
            p.copy_(t.t() if dense else t)
            seen.add(name)
    # Every torch parameter must have been named (a module burn_params does not know would be skipped).
    assert n_params == len(list(nets.parameters())), 'burn_params missed a parameter'
    extra = sorted(set(tensors) - seen)
    if extra:
        raise WeightsError(f'{path}: tensor {extra[0]} is not a parameter of the {c["method"]} model of '
                           f'its config ({len(extra)} unexpected tensors)')
    nets.eval()
    return info, nets


# ---- observations and actions ----

def downsample(frame, size):
    """`replay::downsample`: block-average a square HWC uint8 frame to side `size`, rounding
    half up with integer arithmetic ((sum + area/2) / area), exactly as the Rust code."""
    side = frame.shape[0]
    if side == size:
        return frame
    f = side // size
    s = frame.reshape(size, f, size, f, 3).astype(np.uint32).sum(axis=(1, 3))
    area = f * f
    return ((s + area // 2) // area).astype(np.uint8)


def network_input(frame, size):
    """A (96, 96, 3) env frame (or one already `size`×`size`) → [1, 3, size, size] float32 with
    pixels/255 − 0.5 (`replay::push_chw`: HWC → CHW, the division in f32)."""
    frame = np.asarray(frame)
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3 or frame.shape[0] != frame.shape[1] \
            or frame.shape[0] not in (ENV_SIZE, size):
        raise ValueError(f'a frame must be a ({ENV_SIZE}, {ENV_SIZE}, 3) or ({size}, {size}, 3) uint8 array, '
                         f'got shape {frame.shape} dtype {frame.dtype}')
    small = downsample(frame, size)
    x = torch.from_numpy(np.ascontiguousarray(small.transpose(2, 0, 1))).to(torch.float32)
    return (x / 255.0 - 0.5).unsqueeze(0)


def to_env(action_map, a):
    """`ActionMap::to_env`, in f32: policy space [-1, 1]^3 → env (steer, gas, brake)."""
    a = np.asarray(a, np.float32)
    one, half = np.float32(1), np.float32(2)
    if action_map == 'affine':
        pedal = lambda x: np.clip((x + one) / half, 0, 1)  # noqa: E731
    elif action_map == 'clip':
        pedal = lambda x: np.clip(x, 0, 1)  # noqa: E731
    else:
        raise ValueError(f'unknown action_map {action_map!r}')
    return np.array([np.clip(a[0], -1, 1), pedal(a[1]), pedal(a[2])], np.float32)


def from_env(action_map, env_action):
    """`ActionMap::from_env`: env (steer, gas, brake) → policy space, in f64 then rounded to f32
    (affine: 2x − 1; clip: the pedal itself, a released pedal maps to 0)."""
    s, g, b = (float(x) for x in env_action)
    if action_map == 'affine':
        pedal = lambda x: min(max(2.0 * x - 1.0, -1.0), 1.0)  # noqa: E731
    elif action_map == 'clip':
        pedal = lambda x: min(max(x, 0.0), 1.0)  # noqa: E731
    else:
        raise ValueError(f'unknown action_map {action_map!r}')
    return np.array([min(max(s, -1.0), 1.0), pedal(g), pedal(b)], np.float32)


class TorchPolicy:
    """One car's decentralised filter in evaluation mode, as `Racer::act` with one car
    (`dlc/src/agent.rs`) and the harness's `CheckpointAgent` (`dlc/src/checkpoint_agent.rs`)."""

    def __init__(self, path, dtype=torch.float32):
        """`dtype` float64 runs the same networks in double precision (the burn agent is f32):
        `check_torch_policy.py` uses it to measure how far f32 rounding alone moves the actions."""
        self.path, self.dtype = path, dtype
        self.info, self.nets = load(path)
        self.nets.to(dtype)
        self.cfg = self.info['config']
        self.method = self.cfg['method']
        self.n = 1 if self.method == 'individual' else 2
        self.reset()

    def reset(self):
        """Back to the initial state (new race): zero deter and stoch, zero previous actions."""
        c, n = self.cfg, self.n
        self.deter = torch.zeros(1, n * c['deter'], dtype=self.dtype)
        self.stoch = torch.zeros(1, n * c['stoch'], dtype=self.dtype)
        # Previous actions in cell layout [1, n·3]: ego, then (joint cells) opponent, policy space.
        self.prev = torch.zeros(1, n * ACT, dtype=self.dtype)

    @torch.no_grad()
    def act(self, own_frame, opponent_frame=None, opponent_prev_env_action=None):
        """One step: update the filter with what the car sees and return (mean, env_action), both
        float32 (3,): the action mode in policy space [-1, 1]^3 and the env action (steer, gas,
        brake) by the config's action map.

        `opponent_frame` and `opponent_prev_env_action` (the env action the opponent took at the
        previous step) are read by `joint` only; without them it sees its own frame and a zero
        action in the opponent slot (racing alone)."""
        w, c = self.nets.world, self.cfg
        size = c['image_size']
        own = network_input(own_frame, size).to(self.dtype)
        z = w.encoder(own)
        if self.method == 'individual':
            emb = z
        elif self.method == 'joint':
            # Privileged: the opponent's true frame and its previous action (mapped back to policy
            # space by `from_env_action`) overwrite the opponent halves.
            opp_a = np.zeros(ACT, np.float32) if opponent_prev_env_action is None \
                else from_env(c['action_map'], opponent_prev_env_action)
            self.prev[0, ACT:] = torch.from_numpy(opp_a).to(self.dtype)
            opp = own if opponent_frame is None else network_input(opponent_frame, size).to(self.dtype)
            emb = torch.cat([z, w.encoder(opp)], 1)
        else:  # dlc: the observer predicts the opponent's embedding from the ego frame.
            emb = torch.cat([z, w.observer(own)], 1)
        h, _, _ = w.rssm.prior(self.stoch, self.prev, self.deter)
        qm, _ = w.rssm.post(h, emb)
        # Evaluation: the posterior mean is the state (no sample).
        self.deter, self.stoch = h, qm
        feats = w.rssm.feats(h, qm)  # agent-major rows: ego, then (joint cells) opponent
        a = self.nets.actor.mode(feats[:1])
        self.prev[0, :ACT] = a[0]
        if self.method == 'dlc':
            # ã^¬i: the action model's mode on the opponent half feeds the next prior step.
            self.prev[0, ACT:] = self.nets.actor.mode(feats[1:2])[0]
        mean = a[0].numpy().astype(np.float32)
        return mean, to_env(c['action_map'], mean)


def act_on_observations(policy, obs):
    """Acts on an observations file's arrays (see the module doc); yields (step, mean, env_action)."""
    own = obs['own']
    t_steps = own.shape[0]
    opp = obs['opponent'] if 'opponent' in obs else None
    opp_prev = obs['opponent_prev_action'] if 'opponent_prev_action' in obs else None
    resets = obs['reset'] if 'reset' in obs else np.eye(1, t_steps, dtype=bool)[0]
    for name, arr in [('opponent', opp), ('opponent_prev_action', opp_prev), ('reset', resets)]:
        if arr is not None and arr.shape[0] != t_steps:
            raise ValueError(f'{name} has {arr.shape[0]} steps, own has {t_steps}')
    for t in range(t_steps):
        if resets[t]:
            policy.reset()
        mean, env_a = policy.act(own[t], None if opp is None else opp[t], None if opp_prev is None else opp_prev[t])
        yield t, mean, env_a


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('weights', help='a weights file FILE.safetensors (docs/dlc.md#weights-files)')
    ap.add_argument('--observations', help='an .npz of one car\'s observations (layout in the module doc)')
    ap.add_argument('--threads', type=int, default=1, help='torch threads (default 1)')
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    try:
        policy = TorchPolicy(args.weights)
    except WeightsError as e:
        sys.exit(f'error: {e}')
    if not args.observations:
        c = policy.cfg
        print(json.dumps(dict(weights=args.weights, method=policy.method, preset=c.get('preset'),
                              races_done=policy.info['races_done'], train_steps=policy.info['train_steps'],
                              image_size=c['image_size'], action_map=c['action_map'],
                              params=sum(p.numel() for p in policy.nets.parameters()))))
        return
    with np.load(args.observations) as f:
        obs = {k: f[k] for k in f.files}
    for t, mean, env_a in act_on_observations(policy, obs):
        # repr of an f32 widened to f64: exact, so the lines can be compared bit for bit.
        print(json.dumps(dict(step=t, mean=[float(x) for x in mean], env_action=[float(x) for x in env_a])),
              flush=True)


if __name__ == '__main__':
    main()
