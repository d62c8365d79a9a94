#!/usr/bin/env python3
"""Checks `torch_policy.py` against burn: the same weights file (`docs/dlc.md#weights-files`) must
act the same in PyTorch (`TorchPolicy`) as in the harness (`mcr_bench.Agent("checkpoint:FILE")`).

For each weights file, races two cars with `mcr_bench.parallel_env(num_agents=2)`: car 0 is driven
by burn's checkpoint agent, car 1 by an opponent agent (default `random:seed=5`, so the opponent's
frames and actions, which `joint` reads, vary). At every step TorchPolicy sees what burn's agent
sees (own frame, the opponent's frame and previous env action), and the two actions are compared in
policy space (the action means, tanh(mean) in [-1, 1]^3): steer and clip pedals as they are, affine
pedals as 2 x the env difference (a released clip pedal hides its mean on both sides).

The criterion (--tol, default 1e-4) holds on the first --strict-steps (default 20) observations of
every race. Later in a race both filters carry 20+ steps of recurrent state, and f32 rounding (burn
and torch sum in different orders) grows in it: each line also reports the whole-race maximum and,
as the yardstick for that growth, how far torch's own f32 run drifts from the same networks in f64
(docs/dlc.md#weights-files). The recorded observations are also written as an npz (torch_policy.py's
layout) and replayed through the CLI, which must print exactly the in-process actions. Exit status
1 on any failure.

    python3 scripts/reference/check_torch_policy.py            # the committed baselines
    python3 scripts/reference/check_torch_policy.py --weights A.safetensors B.safetensors

Needs the `mcr_bench` package (`pip install ./python`) and torch (and numpy) in one environment.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_policy  # noqa: E402

import mcr_bench  # noqa: E402

# The committed baselines (results/reference/quick/agents/, docs/dlc.md#weights-files).
AGENTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'results', 'reference', 'quick', 'agents')
BASELINES = [os.path.join(AGENTS, f'{m}-s{k}.safetensors') for m in ('individual', 'joint', 'dlc') for k in range(3)]


def mean_diff(action_map, a, b):
    """|difference| of two env actions, per component, in policy space (see the module doc)."""
    d = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64))
    if action_map == 'affine':
        d[1:] *= 2.0  # env pedal = (mean + 1) / 2
    return d


def record_and_compare(path, args):
    """Races `args.races` races of `args.steps` steps with burn driving car 0; returns (the file's
    method, a dict of the measured differences, the recorded observations in torch_policy's npz
    layout plus burn's env actions, TorchPolicy's env actions)."""
    burn = mcr_bench.Agent(f'checkpoint:{path}')
    opponent = mcr_bench.Agent(args.opponent)
    policy = torch_policy.TorchPolicy(path)
    double = torch_policy.TorchPolicy(path, dtype=torch.float64)
    amap = policy.cfg['action_map']
    env = mcr_bench.parallel_env(num_agents=2, max_steps=args.steps, direction='ccw', start_order='identity')
    rec = {k: [] for k in ('own', 'opponent', 'opponent_prev_action', 'reset', 'burn_env_action')}
    torch_env = []
    m = dict(strict=0.0, strict_at=None, race=0.0, race_at=None, f64_drift=0.0)
    for race in range(args.races):
        obs, infos = env.reset(seed=args.track_seed + race)
        burn.reset(0, 0, 2, env=env)
        opponent.reset(race, 1, 2, env=env)
        policy.reset()
        double.reset()
        prev = np.zeros((2, 3))  # the env actions of the previous step, car order (zeros at the start)
        for t in range(args.steps):
            frames = [obs['car_0'], obs['car_1']]
            # burn: float64 gives its f32 action exactly, as the harness applies it.
            a_burn = burn.act(frames[0], all_observations=frames, prev_actions=prev, dtype=np.float64)
            _, a_torch = policy.act(frames[0], opponent_frame=frames[1], opponent_prev_env_action=prev[1])
            _, a_double = double.act(frames[0], opponent_frame=frames[1], opponent_prev_env_action=prev[1])
            # burn's agent returns env actions; mean_diff compares them as means (module doc).
            d = float(mean_diff(amap, a_burn, a_torch).max())
            if t < args.strict_steps and d > m['strict']:
                m['strict'], m['strict_at'] = d, dict(race=race, step=t)
            if d > m['race']:
                m['race'], m['race_at'] = d, dict(race=race, step=t)
            m['f64_drift'] = max(m['f64_drift'], float(mean_diff(amap, a_double, a_torch).max()))
            state = infos['car_1']['state'] if opponent.uses_state else None
            a_opp = opponent.act(frames[1], state, dtype=np.float64)
            rec['own'].append(frames[0])
            rec['opponent'].append(frames[1])
            rec['opponent_prev_action'].append(prev[1].copy())
            rec['reset'].append(t == 0)
            rec['burn_env_action'].append(a_burn)
            torch_env.append(a_torch)
            obs, _, _, _, infos = env.step({'car_0': a_burn, 'car_1': a_opp})
            prev = np.stack([a_burn, a_opp])
            if not env.agents:  # the race ended (truncated at args.steps, or a car left the field)
                break
    arrays = {k: np.asarray(v) for k, v in rec.items()}
    return policy.method, m, arrays, np.asarray(torch_env)


def cli_actions(path, npz):
    """The env actions torch_policy.py's CLI prints for an observations file."""
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'torch_policy.py')
    out = subprocess.run([sys.executable, script, path, '--observations', npz], check=True,
                         capture_output=True, text=True).stdout
    return np.array([json.loads(line)['env_action'] for line in out.splitlines()], np.float32)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--weights', nargs='+', default=BASELINES,
                    help='weights files (default: the nine committed baselines)')
    ap.add_argument('--steps', type=int, default=50, help='env steps per race (at least 20; default 50)')
    ap.add_argument('--races', type=int, default=2, help='races per file, on consecutive track seeds (default 2)')
    ap.add_argument('--track-seed', type=int, default=1)
    ap.add_argument('--opponent', default='random:seed=5', help='the agent spec that drives car 1')
    ap.add_argument('--tol', type=float, default=1e-4,
                    help='max |action mean difference| over the strict steps (default 1e-4)')
    ap.add_argument('--strict-steps', type=int, default=20,
                    help='the first steps of each race that --tol holds on (default 20)')
    ap.add_argument('--threads', type=int, default=1, help='torch threads (default 1)')
    ap.add_argument('--keep', help='write the recorded npz files into this directory')
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    failed = False
    tmp = tempfile.TemporaryDirectory(prefix='check-torch-policy-')
    for path in args.weights:
        t0 = time.perf_counter()
        try:
            method, m, arrays, torch_env = record_and_compare(path, args)
        except (torch_policy.WeightsError, mcr_bench.AgentSpecError, OSError) as e:
            # A file either side cannot load (burn's agent loads first, so its message comes first).
            print(json.dumps(dict(weights=path, ok=False, error=str(e))))
            failed = True
            continue
        steps = len(torch_env)
        npz = os.path.join(args.keep or tmp.name, os.path.basename(path).replace('.safetensors', '') + '.npz')
        if args.keep:
            os.makedirs(args.keep, exist_ok=True)
        np.savez_compressed(npz, **arrays)
        # The CLI on the recorded file must print exactly what TorchPolicy gave in process.
        cli_same = bool(np.array_equal(cli_actions(path, npz), torch_env))
        # Every race must have lasted the strict steps (a car that leaves the field ends it).
        starts = list(np.flatnonzero(arrays['reset'])) + [steps]
        enough = len(starts) == args.races + 1 and all(b - a >= args.strict_steps for a, b in zip(starts, starts[1:]))
        ok = m['strict'] <= args.tol and enough and cli_same
        failed |= not ok
        print(json.dumps(dict(weights=path, method=method, ok=ok, steps=steps,
                              strict_steps=args.strict_steps, max_abs_diff=m['strict'], worst_at=m['strict_at'],
                              tol=args.tol, race_max_abs_diff=m['race'], race_worst_at=m['race_at'],
                              torch_f32_vs_f64=m['f64_drift'], cli_matches=cli_same,
                              seconds=round(time.perf_counter() - t0, 1))), flush=True)
    tmp.cleanup()
    sys.exit(1 if failed else 0)


if __name__ == '__main__':
    main()
