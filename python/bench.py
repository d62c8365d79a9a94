#!/usr/bin/env python3
"""Throughput of the Python package against the Rust env on the same machine.

    python python/bench.py --json [--steps 20000] [--num-envs 16] [--harness target/debug/harness]

Prints env steps/s (2 cars, both 96x96 views rendered, random actions) of ``parallel_env`` (one
env, one thread) and of ``VectorEnv`` (on 1 thread and on every core), and beside them
``harness bench-env --agents 2`` (one env, one thread, in Rust). ``parallel_env``'s per-step
overhead is its step time minus the Rust step time on the same env steps (bench-env's action
pattern, run in this process by ``_core._bench_rust_steps`` and through ``parallel_env`` in
alternating chunks, so that other load slows both alike); ``VectorEnv``'s per-thread figure is its
steps/s on 1 thread divided by the Rust figure, and, on the same env steps, divided by a Rust
loop over as many envs on one thread (``_core._bench_rust_vec_steps``: num_envs envs do not fit
in the caches one env fits in). Throughputs are the best of ``--repeats`` runs.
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

# Run as `python python/bench.py`, Python puts python/ first on sys.path, where the package's sources
# sit without the built extension: import the installed package instead.
_HERE = Path(__file__).resolve().parent
sys.path = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
import mcr_bench  # noqa: E402
from mcr_bench import _core  # noqa: E402

REPO = _HERE.parent


def random_actions(rng, shape):
    return rng.uniform([-1, 0, 0], [1, 1, 1], size=(*shape, 3)).astype(np.float32)


def bench_parallel(steps: int, agents: int) -> float:
    """Random actions: steps/s of parallel_env (a race that ends is reset, as in bench-env)."""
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


def _pattern_chunk(agents: int, steps: int, offset: int) -> float:
    """Seconds for bench-env's steps offset..offset+steps through parallel_env, from reset(seed=0)."""
    env = mcr_bench.parallel_env(num_agents=agents)
    env.reset(seed=0)
    names = env.possible_agents
    batches = []
    for k in range(offset, offset + steps):
        steer = float(np.sin(k / 25.0)) * 0.6
        batches.append(
            {a: np.array([steer if i % 2 == 0 else -steer, 0.6, 0.0], np.float64) for i, a in enumerate(names)}
        )
    t0 = time.perf_counter()
    for b in batches:
        env.step(b)
        if not env.agents:
            env.reset()
    return time.perf_counter() - t0


def bench_overhead(steps: int, agents: int, chunk: int = 1000):
    """The same env steps (bench-env's action pattern) in Rust and through parallel_env, in this
    process, interleaved in chunks so that a busy machine slows both alike → (Rust steps/s,
    parallel_env steps/s, µs per step the Python layer adds)."""
    rust = py = 0.0
    for off in range(0, steps, chunk):
        rust += _core._bench_rust_steps(agents, chunk, off)
        py += _pattern_chunk(agents, chunk, off)
    n = (steps + chunk - 1) // chunk * chunk
    return n / rust, n / py, (py - rust) / n * 1e6


def _vector_pattern_chunk(num_envs: int, agents: int, steps: int, offset: int) -> float:
    """Seconds for bench-env's steps offset..offset+steps of every env of VectorEnv(threads=1)."""
    v = mcr_bench.VectorEnv(num_envs, num_agents=agents, threads=1)
    v.reset(seed=0)
    batches = []
    for k in range(offset, offset + steps):
        steer = float(np.sin(k / 25.0)) * 0.6
        one = np.array([[steer if i % 2 == 0 else -steer, 0.6, 0.0] for i in range(agents)], np.float32)
        batches.append(np.broadcast_to(one, (num_envs, agents, 3)).copy())
    t0 = time.perf_counter()
    for b in batches:
        v.step(b)
    return time.perf_counter() - t0


def bench_vector_overhead(steps: int, num_envs: int, agents: int, chunk: int = 250):
    """The same env steps on one thread in Rust (a loop over num_envs envs) and through
    VectorEnv(threads=1), interleaved in chunks → (Rust env steps/s, VectorEnv env steps/s)."""
    rust = py = 0.0
    per = max(1, steps // num_envs)
    for off in range(0, per, chunk):
        rust += _core._bench_rust_vec_steps(num_envs, agents, chunk, off)
        py += _vector_pattern_chunk(num_envs, agents, chunk, off)
    n = (per + chunk - 1) // chunk * chunk * num_envs
    return n / rust, n / py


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
    p.add_argument("--repeats", type=int, default=3, help="interleaved repeats; the best of each is shown")
    p.add_argument("--harness", help="the harness binary (default: target/debug/harness)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    a = p.parse_args()

    harness = find_harness(a.harness)
    # Interleaved repeats, best of each: the figures are throughputs, and a busy machine only
    # ever makes a run slower.
    runs = {"rust": [], "parallel": [], "vec1": [], "vec_all": [], "overhead": [], "vec_overhead": []}
    for _ in range(a.repeats):
        r = bench_rust(harness, a.steps, a.agents)
        if r is not None:
            runs["rust"].append(r)
        runs["parallel"].append(bench_parallel(a.steps, a.agents))
        runs["vec1"].append(bench_vector(a.steps, a.num_envs, a.agents, 1))
        runs["vec_all"].append(bench_vector(a.steps, a.num_envs, a.agents, None))
        runs["overhead"].append(bench_overhead(a.steps, a.agents))
        runs["vec_overhead"].append(bench_vector_overhead(a.steps, a.num_envs, a.agents))
    best = {k: (max(v) if v else None) for k, v in runs.items() if "overhead" not in k}
    # The run with the fastest Rust chunks is the least disturbed one.
    in_rust, in_py, overhead_us = max(runs["overhead"], key=lambda r: r[0])
    vec_rust, vec_py = max(runs["vec_overhead"], key=lambda r: r[0])
    rust = best["rust"]
    res = {
        "agents": a.agents,
        "render": True,
        "steps": a.steps,
        "repeats": a.repeats,
        "num_envs": a.num_envs,
        "cpus": os.cpu_count(),
        "load_average": os.getloadavg()[0],
        "rust_bench_env_steps_per_s": rust,
        "parallel_env_steps_per_s": best["parallel"],
        "vector_env_steps_per_s_1_thread": best["vec1"],
        "vector_env_steps_per_s_all_threads": best["vec_all"],
        "vector_env_threads": mcr_bench.VectorEnv(1).threads,
        "vector_env_1_thread_vs_rust": None if rust is None else best["vec1"] / rust,
        "same_steps_rust_in_process_steps_per_s": in_rust,
        "same_steps_parallel_env_steps_per_s": in_py,
        "parallel_env_overhead_us_per_step": overhead_us,
        "same_steps_rust_loop_over_num_envs_steps_per_s": vec_rust,
        "same_steps_vector_env_1_thread_steps_per_s": vec_py,
        "same_steps_vector_env_1_thread_vs_rust_loop": vec_py / vec_rust,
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
