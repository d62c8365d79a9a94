"""`VectorEnv`: many envs stepped on Rust threads, as a Gymnasium vector env."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector import VectorEnv as _GymVectorEnv
from gymnasium.vector.utils import batch_space

from . import _checks
from ._core import CoreVectorEnv
from ._parallel import _check_env_args


class VectorEnv(_GymVectorEnv):
    """``num_envs`` envs of ``num_agents`` cars each, stepped on Rust threads (the env crate's
    ``VecEnv``) with the GIL released.

    - ``reset(seed=S)`` resets env i with ``env_seed(S, i)`` (``mcr_bench.env_seed``, the harness's
      track seed of track i under master seed S); ``seed`` may also be a list of one seed per env
      (used as given), or None (continue every env's streams; the first reset uses S = 0).
    - ``step(actions)``: actions ``(num_envs, num_agents, 3)`` → observations ``(num_envs,
      num_agents, 96, 96, 3)`` uint8, rewards ``(num_envs, num_agents)`` float32, terminated and
      truncated ``(num_envs,)`` bool, infos (``step``, ``tiles_visited``, ``returns`` float64,
      ``reset``, each with its ``_key`` mask).
    - Auto-reset, Gymnasium's next-step mode: the step where env i ends returns its last
      observation with terminated or truncated set; the next step resets env i instead of stepping it
      (its actions are ignored) and returns the new race's first observation, reward 0, not
      terminated, ``infos["reset"][i]`` True. Reset draws continue env i's streams (a new track).
    - ``threads``: None for rayon's global pool (one thread per core), or a count. Results are
      identical for any count.
    - Ctrl-C during ``step``: signal handlers run while the envs step (from 16 envs; with fewer,
      right after the step, which takes a millisecond or two); a step is all or nothing, so
      it finishes, and the ``KeyboardInterrupt`` it then raises carries the step's return value as
      ``e.step_result`` (the envs have taken that step).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs, num_agents=2, max_steps=1000, threads=None, *, direction=None, start_order=None):
        num_envs = _checks.check_int(num_envs, "num_envs", 1, 65536)
        num_agents, max_steps = _check_env_args(num_agents, max_steps, direction, start_order, None)
        if threads is not None:
            threads = _checks.check_int(threads, "threads", 1, 4096, " or None (one per core)")
        self._core = CoreVectorEnv(num_envs, num_agents, max_steps, threads, direction, start_order)
        self.num_envs = num_envs
        self.num_agents = num_agents
        self.single_observation_space = spaces.Box(0, 255, (num_agents, *_checks.OBS_SHAPE), np.uint8)
        self.single_action_space = spaces.Box(
            np.tile(_checks.ACTION_LOW, (num_agents, 1)), np.tile(_checks.ACTION_HIGH, (num_agents, 1)), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._shape = (num_envs, num_agents)

    @property
    def threads(self):
        """How many threads step the envs."""
        return self._core.threads

    def _obs(self, b):
        return np.ndarray((*self._shape, *_checks.OBS_SHAPE), np.uint8, b)

    def _infos(self, d):
        e, a = self._shape
        masks = np.ones((4, e), dtype=bool)
        return {
            "step": np.frombuffer(d["step"], "<i8"),
            "tiles_visited": np.ndarray((e, a), "<i8", d["tiles_visited"]),
            "returns": np.ndarray((e, a), "<f8", d["returns"]),
            "reset": np.frombuffer(d["reset"], np.bool_),
            "_step": masks[0],
            "_tiles_visited": masks[1],
            "_returns": masks[2],
            "_reset": masks[3],
        }

    def reset(self, *, seed=None, options=None):
        if seed is None:
            obs, infos = _checks.exclusive(self._core.reset)
        elif isinstance(seed, (list, tuple, np.ndarray)):
            seeds = [_checks.check_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]
            if len(seeds) != self.num_envs or any(s is None for s in seeds):
                raise ValueError(f"seed as a list needs one int per env ({self.num_envs}), got {list(seed)!r}")
            obs, infos = _checks.exclusive(self._core.reset, seeds=seeds)
        else:
            s = _checks.check_seed(seed)
            super().reset(seed=s)
            obs, infos = _checks.exclusive(self._core.reset, seed=s)
        return self._obs(obs), self._infos(infos)

    def step(self, actions):
        arr = _checks.check_batch_actions(actions, (*self._shape, 3))
        obs, rew, term, trunc, infos, raised = _checks.exclusive(self._core.step, arr.tobytes())
        result = (
            self._obs(obs),
            np.ndarray(self._shape, "<f4", rew),
            np.frombuffer(term, np.bool_),
            np.frombuffer(trunc, np.bool_),
            self._infos(infos),
        )
        if raised is not None:
            # Ctrl-C (or a signal handler's exception) arrived during the step: the step finished,
            # and its result rides on the exception, so no step is applied unseen.
            raised.step_result = result
            raise raised
        return result

    def close_extras(self, **kwargs):
        pass
