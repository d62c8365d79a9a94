"""`parallel_env` (PettingZoo's ParallelEnv) and `env` (its AEC form) over the Rust env."""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from . import _checks
from ._core import CoreEnv, EpisodeOverError, InvalidActionError

RENDER_SIZE = 400


def _check_env_args(num_agents, max_steps, direction, start_order, render_mode, max_agents=_checks.MAX_AGENTS):
    num_agents = _checks.check_int(num_agents, "num_agents", 1, max_agents)
    max_steps = _checks.check_int(max_steps, "max_steps", 1, 2**32 - 1, " (the time limit, default 1000)")
    _checks.check_choice(direction, "direction", (None, "ccw", "cw"))
    _checks.check_choice(start_order, "start_order", (None, "identity", "random"))
    _checks.check_choice(render_mode, "render_mode", (None, "rgb_array"))
    return num_agents, max_steps


def observation_space() -> spaces.Box:
    return spaces.Box(0, 255, _checks.OBS_SHAPE, np.uint8)


def action_space() -> spaces.Box:
    return spaces.Box(_checks.ACTION_LOW.copy(), _checks.ACTION_HIGH.copy(), dtype=np.float32)


class MultiCarRacingParallelEnv(ParallelEnv):
    """MultiCarRacing-v0 as a PettingZoo ParallelEnv; agents ``car_0`` … ``car_{N-1}``.

    Every car acts every step; the race ends for all cars at once (a car visited every tile or one
    left the playfield: terminated; ``max_steps`` reached: truncated), and then ``agents`` is empty
    until the next ``reset``. ``infos[a]["state"]`` is the env's privileged state after the step (one
    dict shared by all agents of a step). Observations are fresh, writable arrays every step.
    """

    metadata = {
        "name": "mcr_bench_multi_car_racing_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 50,
        "is_parallelizable": True,
    }

    def __init__(self, num_agents=2, max_steps=1000, direction=None, start_order=None, render_mode=None):
        n, max_steps = _check_env_args(num_agents, max_steps, direction, start_order, render_mode)
        self._core = CoreEnv(n, max_steps, direction, start_order)
        self.render_mode = render_mode
        self.possible_agents = [f"car_{i}" for i in range(n)]
        self.agents = []
        self._live = frozenset()
        self._obs_shape = (n, *_checks.OBS_SHAPE)
        self.observation_spaces = {a: observation_space() for a in self.possible_agents}
        self.action_spaces = {a: action_space() for a in self.possible_agents}

    def observation_space(self, agent):
        try:
            return self.observation_spaces[agent]
        except (KeyError, TypeError):
            raise ValueError(f"unknown agent {agent!r}; the agents are {', '.join(self.possible_agents)}") from None

    def action_space(self, agent):
        try:
            return self.action_spaces[agent]
        except (KeyError, TypeError):
            raise ValueError(f"unknown agent {agent!r}; the agents are {', '.join(self.possible_agents)}") from None

    def _wrap(self, obs_bytes):
        return np.ndarray(self._obs_shape, np.uint8, obs_bytes)

    def reset(self, seed=None, options=None):
        """Starts a race. ``seed`` seeds the track (gym 0.17's seeding) and the direction and start
        draws; ``None`` continues the env's streams (a new track; a never-seeded env behaves as
        seeded with 0). ``options`` is accepted and ignored."""
        seed = _checks.check_seed(seed)
        obs_bytes, state = _checks.exclusive(self._core.reset, seed)
        obs = self._wrap(obs_bytes)
        self.agents = self.possible_agents[:]
        self._live = frozenset(self.agents)
        observations = {a: obs[i] for i, a in enumerate(self.possible_agents)}
        infos = {a: {"state": state} for a in self.possible_agents}
        return observations, infos

    def step(self, actions):
        agents = self.agents
        if not agents:
            raise EpisodeOverError(
                "step() called with no live agents: the race has ended (or reset() was never called); call reset()"
            )
        if type(actions) is dict:
            # The common input (an ndarray per live agent) is checked and stepped in Rust.
            out = _checks.exclusive(self._core.step_agents, actions, agents)
            if out is not None:
                if out[2][agents[0]] or out[3][agents[0]]:
                    self.agents = []
                    self._live = frozenset()
                return out
        try:
            complete = actions.keys() == self._live
        except AttributeError:
            raise InvalidActionError(f"actions must be a dict {{agent: action}} for {', '.join(agents)}") from None
        if not complete:
            unknown = [a for a in actions if a not in self._live]
            if unknown:
                raise InvalidActionError(
                    f"unknown agent {unknown[0]!r} in actions; the agents are {', '.join(self.possible_agents)}"
                )
            missing = [a for a in agents if a not in actions]
            raise InvalidActionError(f"no action for {', '.join(missing)}: every live agent acts every step")
        flat = []
        for a in agents:
            flat += _checks.check_action(actions[a], a)
        obs_bytes, rewards, terminated, truncated, state = _checks.exclusive(self._core.step, flat)
        observations = dict(zip(agents, np.ndarray(self._obs_shape, np.uint8, obs_bytes)))
        rew = dict(zip(agents, rewards))
        terms = dict.fromkeys(agents, terminated)
        truncs = dict.fromkeys(agents, truncated)
        infos = {a: {"state": state} for a in agents}
        if terminated or truncated:
            self.agents = []
            self._live = frozenset()
        return observations, rew, terms, truncs, infos

    def render(self):
        """``render_mode="rgb_array"``: the top-down view of the race (the track and every car, a ring
        around each), a (400, 400, 3) uint8 array."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        buf = _checks.exclusive(self._core.render_topdown, RENDER_SIZE)
        return np.frombuffer(buf, np.uint8).reshape(RENDER_SIZE, RENDER_SIZE, 3)

    def close(self):
        pass

    # --- extras beyond the PettingZoo API ---

    @property
    def track(self):
        """The current track: ``points`` (an (n, 4) float64 array of alpha, beta, x, y: the
        centreline), ``n_tiles``, ``attempts``, ``n_kerb_quads``."""
        t = self._core.track()
        t["points"] = np.array(t["points"], dtype=np.float64).reshape(-1, 4)
        return t

    def race_state(self):
        """The privileged state now (what ``infos[a]["state"]`` holds after each step)."""
        return self._core.state()

    @property
    def direction(self):
        """``"ccw"`` or ``"cw"``: the direction of the current race."""
        return self._core.direction


def parallel_env(num_agents=2, max_steps=1000, direction=None, start_order=None, render_mode=None):
    """MultiCarRacing-v0 as a PettingZoo ParallelEnv.

    ``direction``: None (drawn from the reset seed, the original's default), "ccw" or "cw";
    ``start_order``: None or "random" (a seeded permutation of the grid slots every reset) or
    "identity" (car i in slot i); ``render_mode``: None or "rgb_array".
    """
    return MultiCarRacingParallelEnv(num_agents, max_steps, direction, start_order, render_mode)


def env(**kwargs):
    """The AEC form: PettingZoo's ``parallel_to_aec(parallel_env(**kwargs))``."""
    return parallel_to_aec(parallel_env(**kwargs))
