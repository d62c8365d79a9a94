#!/usr/bin/env python3
"""Throughput of the Python package against the Rust env on the same machine.

    python python/bench.py --json [--steps 20000] [--num-envs 16] [--harness target/debug/harness]

Prints env steps/s (2 cars, both 96x96 views rendered, random actions) of ``parallel_env`` (one
env, one thread) and of ``VectorEnv`` (on 1 thread and on every core), and beside them
``harness bench-env --agents 2`` (one env, one thread, in Rust). ``parallel_env``'s per-step
overhead is its step time minus the Rust step time; ``VectorEnv``'s per-thread figure is
its steps/s on 1 thread divided by the Rust figure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import mcr_bench

REPO = Path(__file__).resolve().parents[1]


def random_actions(rng, shape):
    return rng.uniform([-1, 0, 0], [1, 1, 1], size=(*shape, 3)).astype(np.float32)


def bench_parallel(steps: int, agents: int) -> float:
    env = mcr_bench.parallel_env(num_agents=agents)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = random_actions(rng, (steps, agents))
    names = env.possible_agents
    batches = [{a: acts[k, i] for i, a in enumerate(names)} for k in range(steps)]
    t0 = time.perf_counter()
    for k in range(steps):
        if not env.agents:
            env.reset()
        env.step(batches[k])
    return steps / (time.perf_counter() - t0)


def bench_vector(steps: int, num_envs: int, agents: int, threads) -> float:
    v = mcr_bench.VectorEnv(num_envs, num_agents=agents, threads=threads)
    v.reset(seed=0)
    rng = np.random.default_rng(0)
    n = max(1, steps // num_envs)
    acts = random_actions(rng, (64, num_envs, agents))
    t0 = time.perf_counter()
    for k in range(n):
        v.step(acts[k % 64])
    return n * num_envs / (time.perf_counter() - t0)


def find_harness(given: str | None) -> Path | None:
    if given:
        return Path(given)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for p in (target / "debug" / "harness", target / "release" / "harness"):
        if p.exists():
            return p
    return None


def bench_rust(harness: Path | None, steps: int, agents: int):
    if harness is None or not harness.exists():
        return None
    out = subprocess.run(
        [str(harness), "bench-env", "--agents", str(agents), "--steps", str(steps), "--json"],
        capture_output=True, text=True, check=True,
    ).stdout
    return json.loads(out)["env_steps_per_s"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--agents", type=int, default=2)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--harness", help="the harness binary (default: target/debug/harness)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    a = p.parse_args()

    rust = bench_rust(find_harness(a.harness), a.steps, a.agents)
    par = bench_parallel(a.steps, a.agents)
    vec1 = bench_vector(a.steps, a.num_envs, a.agents, 1)
    vec_all = bench_vector(a.steps, a.num_envs, a.agents, None)
    cores = os.cpu_count()
    res = {
        "agents": a.agents,
        "render": True,
        "steps": a.steps,
        "num_envs": a.num_envs,
        "cpus": cores,
        "rust_bench_env_steps_per_s": rust,
        "parallel_env_steps_per_s": par,
        "vector_env_steps_per_s_1_thread": vec1,
        "vector_env_steps_per_s_all_threads": vec_all,
        "vector_env_threads": mcr_bench.VectorEnv(1).threads,
        "parallel_env_overhead_us_per_step": None if rust is None else 1e6 / par - 1e6 / rust,
        "vector_env_1_thread_vs_rust": None if rust is None else vec1 / rust,
    }
    if a.json:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}")
    if rust is None:
        print("no harness binary: build it with `cargo build -p harness` or pass --harness", file=sys.stderr)


if __name__ == "__main__":
    main()
