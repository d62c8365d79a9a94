#!/usr/bin/env python3
"""Checks `torch_policy.py` against burn: the same weights file (`docs/dlc.md#weights-files`) must
act the same in PyTorch (`TorchPolicy`) as in the harness (`mcr_bench.Agent("checkpoint:FILE")`).

For each weights file, races two cars with `mcr_bench.parallel_env(num_agents=2)`: car 0 is driven
by burn's checkpoint agent, car 1 by an opponent agent (default `random:seed=5`, so the opponent's
frames and actions, which `joint` reads, vary). At every step TorchPolicy sees what burn's agent
sees (own frame, the opponent's frame and previous env action) and the two env actions must agree
to within --tol (default: max |difference| <= 1e-4 over every component of every step). The
recorded observations are also written as an npz (torch_policy.py's layout) and replayed through
the CLI, which must print exactly the in-process actions. Exit status 1 on any failure.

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


def record_and_compare(path, args):
    """Races `args.races` races of `args.steps` steps with burn driving car 0; returns (the file's
    method, max abs env action difference, its (race, step), the recorded observations in
    torch_policy's npz layout plus burn's env actions, TorchPolicy's env actions)."""
    burn = mcr_bench.Agent(f'checkpoint:{path}')
    opponent = mcr_bench.Agent(args.opponent)
    policy = torch_policy.TorchPolicy(path)
    env = mcr_bench.parallel_env(num_agents=2, max_steps=args.steps, direction='ccw', start_order='identity')
    rec = {k: [] for k in ('own', 'opponent', 'opponent_prev_action', 'reset', 'burn_env_action')}
    torch_env, worst, worst_at = [], 0.0, None
    for race in range(args.races):
        obs, infos = env.reset(seed=args.track_seed + race)
        burn.reset(0, 0, 2, env=env)
        opponent.reset(race, 1, 2, env=env)
        policy.reset()
        prev = np.zeros((2, 3))  # the env actions of the previous step, car order (zeros at the start)
        for t in range(args.steps):
            frames = [obs['car_0'], obs['car_1']]
            # burn: float64 gives its f32 action exactly, as the harness applies it.
            a_burn = burn.act(frames[0], all_observations=frames, prev_actions=prev, dtype=np.float64)
            _, a_torch = policy.act(frames[0], opponent_frame=frames[1], opponent_prev_env_action=prev[1])
            # Env actions are what burn's agent returns, so they are what is compared. They are the
            # policy-space means through the action map: steer = mean[0] (tanh is already in
            # [-1, 1]); affine pedals (m + 1)/2, so a pedal's env difference is half its mean's;
            # clip pedals max(m, 0), where a released pedal (m <= 0) hides any difference of m.
            # The means still feed the next step's prior, so a mean that differs shows up later.
            d = float(np.abs(a_burn - a_torch.astype(np.float64)).max())
            if d > worst:
                worst, worst_at = d, (race, t)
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
    return policy.method, worst, worst_at, arrays, np.asarray(torch_env)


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
    ap.add_argument('--tol', type=float, default=1e-4, help='max abs env action difference (default 1e-4)')
    ap.add_argument('--min-steps', type=int, default=20, help='fail if fewer steps were compared (default 20)')
    ap.add_argument('--threads', type=int, default=1, help='torch threads (default 1)')
    ap.add_argument('--keep', help='write the recorded npz files into this directory')
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    failed = False
    tmp = tempfile.TemporaryDirectory(prefix='check-torch-policy-')
    for path in args.weights:
        t0 = time.perf_counter()
        try:
            method, worst, at, arrays, torch_env = record_and_compare(path, args)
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
        ok = worst <= args.tol and steps >= args.min_steps and cli_same
        failed |= not ok
        print(json.dumps(dict(weights=path, method=method, ok=ok, steps=steps, max_abs_diff=worst,
                              worst_at=dict(race=at[0], step=at[1]) if at else None, tol=args.tol,
                              cli_matches=cli_same, seconds=round(time.perf_counter() - t0, 1))), flush=True)
    tmp.cleanup()
    sys.exit(1 if failed else 0)


if __name__ == '__main__':
    main()
