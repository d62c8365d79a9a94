"""`Agent`: any harness agent spec in-process; `race`: one race as ``harness race --json`` runs it."""

from __future__ import annotations

import json

import numpy as np

from . import _checks
from ._core import AgentSpecError, CoreAgent, CoreEnv, race_json


def _core_env_of(env) -> CoreEnv:
    core = getattr(getattr(env, "unwrapped", env), "_core", None)
    if not isinstance(core, CoreEnv):
        raise ValueError(
            f"env must be an mcr_bench env (parallel_env(), env() or gymnasium.make('mcr_bench/MultiCarRacing-v0')), "
            f"got {type(env).__name__}"
        )
    return core


class Agent:
    """An agent of the harness in-process, e.g. ``Agent("racer")``, ``Agent("random:seed=3")``,
    ``Agent("pure-pursuit:k=6,gain=2")``, ``Agent("checkpoint:runs/x/train/dlc-s0@60")`` (a trained
    ``individual``, ``joint`` or ``dlc`` agent).

    Call ``reset(seed, car, num_agents, env=env)`` after each ``env.reset`` (the agent learns the
    track and direction from ``env``; agents that read only pixels may omit it), then
    ``act(observation, state)`` each step with the car's observation and ``infos[agent]["state"]``.
    """

    def __init__(self, spec: str):
        if not isinstance(spec, str):
            raise AgentSpecError(f"an agent spec is a string such as 'racer' or 'random:seed=3', got {spec!r}")
        self._core = CoreAgent(spec)

    def __repr__(self):
        return f"mcr_bench.Agent({self.spec!r})"

    @property
    def spec(self) -> str:
        return self._core.spec

    @property
    def uses_state(self) -> bool:
        """Whether ``act`` reads the privileged state (the scripted agents do; learned ones do not)."""
        return self._core.uses_state

    @property
    def uses_pixels(self) -> bool:
        return self._core.uses_pixels

    def reset(self, seed, car, num_agents, env=None):
        """Starts a race: ``seed`` (the agent's own randomness), ``car`` (its index, ``car_{car}``),
        ``num_agents``, and ``env`` (the env it races in, already reset)."""
        seed = _checks.check_seed(seed)
        if seed is None:
            raise ValueError("seed must be an int in [0, 2**64)")
        num_agents = _checks.check_int(num_agents, "num_agents", 1, _checks.MAX_AGENTS)
        car = _checks.check_int(car, "car", 0, num_agents - 1)
        self._core.reset(seed, car, num_agents, None if env is None else _core_env_of(env))

    def act(self, observation, state=None, *, all_observations=None, prev_actions=None, dtype=np.float32):
        """The action for the next step, a (3,) array (float32 by default, the action space's dtype;
        ``dtype=np.float64`` gives the agent's action exactly, as the harness applies it).

        ``all_observations`` (every car's observation, in car order) and ``prev_actions`` (every
        car's previous action) are what the ``joint`` method conditions on; without them it acts as if
        alone on the track."""
        obs = _checks.check_observation(observation)
        all_obs = None
        if all_observations is not None:
            all_obs = [_checks.check_observation(o, f"all_observations[{i}]") for i, o in enumerate(all_observations)]
        prev = None
        if prev_actions is not None:
            prev = [tuple(_checks.check_action(a, f"prev_actions[{i}]")) for i, a in enumerate(prev_actions)]
        s, g, b = self._core.act(obs, state, all_obs, prev)
        return np.array([s, g, b], dtype=dtype)

    __call__ = act


def _adapter(f, who: str):
    """`f(observation, state)` as the core calls an agent: from the observation's bytes, returning
    a checked (steer, gas, brake); `who` names it in errors."""

    def call(pixels, state):
        obs = np.frombuffer(pixels, np.uint8).reshape(_checks.OBS_SHAPE)
        a = _checks.check_action(f(obs, state), who)
        return float(a[0]), float(a[1]), float(a[2])

    return call


def race(agents, track_seed, max_steps=1000, direction="ccw", start_order="identity", seed=0):
    """One race, as ``harness race --json`` runs it; returns the same dict.

    ``agents[i]`` drives car i: a spec string (``"racer"``, ``"mine@pure-pursuit:k=6"``), an
    ``Agent`` (raced by its spec), or a Python callable ``f(observation, state) -> action``
    (labelled ``python:<name>``; ``state["car"]`` is the car it drives). ``direction``: "ccw",
    "cw" or "random" (drawn from the track seed); ``start_order``: "identity" or "random";
    ``seed``: the agents' master seed (``harness race --seed``)."""
    if isinstance(agents, str) or not hasattr(agents, "__iter__"):
        raise ValueError(f"agents must be a list, one per car, e.g. ['racer', 'random']; got {agents!r}")
    track_seed = _checks.check_int(track_seed, "track_seed", 0, 2**64 - 1)
    max_steps = _checks.check_int(max_steps, "max_steps", 1, 2**32 - 1)
    seed = _checks.check_int(seed, "seed", 0, 2**64 - 1)
    _checks.check_choice(direction, "direction", ("ccw", "cw", "random"))
    _checks.check_choice(start_order, "start_order", ("identity", "random"))
    entries = []
    for i, a in enumerate(agents):
        if isinstance(a, str):
            entries.append(a)
        elif isinstance(a, Agent):
            entries.append(a.spec)
        elif callable(a):
            label = f"python:{getattr(a, '__name__', type(a).__name__)}"
            entries.append((label, _adapter(a, f"car {i} ({label})")))
        else:
            raise ValueError(f"agents[{i}] must be a spec string, an Agent or a callable f(observation, state); got {a!r}")
    return json.loads(race_json(entries, track_seed, max_steps, direction, start_order, seed))
