"""mcr_bench: MultiCarRacing-v0 (a faithful Rust port) as PettingZoo and Gymnasium environments,
with the benchmark's scripted and trained (DLC) agents as in-process opponents.

- ``parallel_env(num_agents=2, ...)``: PettingZoo ParallelEnv; ``env(...)``: its AEC form.
- ``gymnasium.make("mcr_bench/MultiCarRacing-v0", num_agents=1)``: the single-car Gymnasium env.
- ``VectorEnv(num_envs, num_agents=2, ...)``: many envs on Rust threads, Gymnasium vector API.
- ``Agent(spec)``: any harness agent (``random``, ``pure-pursuit:…``, ``racer``, ``checkpoint:DIR[@N]``).
- ``race(agents, track_seed, ...)``: one race, the dict ``harness race --json`` prints.
- ``compare(agents, ...)``: your agents (spec strings or Python callables) against the committed
  DLC baselines, as ``harness compare`` runs it; returns the leaderboard.

Same seed and actions give bit-identical observations to the Rust env and the harness.
"""

from ._core import (
    AgentSpecError,
    EpisodeOverError,
    InvalidActionError,
    RustPanicError,
    agent_seed,
    env_seed,
)
from ._agent import Agent, race
from ._compare import compare
from ._gym import ENV_ID, MultiCarRacingEnv
from ._gym import register as _register
from ._parallel import MultiCarRacingParallelEnv, env, parallel_env
from ._vector import VectorEnv

_register()

__all__ = [
    "ENV_ID",
    "Agent",
    "AgentSpecError",
    "EpisodeOverError",
    "InvalidActionError",
    "MultiCarRacingEnv",
    "MultiCarRacingParallelEnv",
    "RustPanicError",
    "VectorEnv",
    "agent_seed",
    "compare",
    "env",
    "env_seed",
    "parallel_env",
    "race",
]
