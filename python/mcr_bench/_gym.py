"""The single-car Gymnasium env, registered as ``mcr_bench/MultiCarRacing-v0``."""

from __future__ import annotations

import gymnasium
import numpy as np

from . import _checks
from ._core import CoreEnv
from ._parallel import RENDER_SIZE, _check_env_args, action_space, observation_space

ENV_ID = "mcr_bench/MultiCarRacing-v0"


class MultiCarRacingEnv(gymnasium.Env):
    """MultiCarRacing-v0 with one car as a Gymnasium env: observation (96, 96, 3) uint8, action
    (steer, gas, brake) float32 in [-1, 0, 0]..[1, 1, 1]. ``terminated``: the car visited every
    tile or left the playfield (reward -100); ``truncated``: ``max_steps`` reached. ``info["state"]``
    is the privileged state after the step. For several cars use ``mcr_bench.parallel_env``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, num_agents=1, max_steps=1000, direction=None, start_order=None, render_mode=None):
        if isinstance(num_agents, bool) or num_agents != 1:
            raise ValueError(
                f"the Gymnasium env drives one car (num_agents=1), got num_agents={num_agents!r}; "
                "for several cars use mcr_bench.parallel_env(num_agents=N) (PettingZoo)"
            )
        _, max_steps = _check_env_args(1, max_steps, direction, start_order, render_mode)
        self._core = CoreEnv(1, max_steps, direction, start_order)
        self.render_mode = render_mode
        self.observation_space = observation_space()
        self.action_space = action_space()

    def reset(self, *, seed=None, options=None):
        """``seed`` seeds the track and the env's own draws; ``None`` continues its streams."""
        seed = _checks.check_seed(seed)
        super().reset(seed=seed)
        obs_bytes, state = _checks.exclusive(self._core.reset, seed)
        return np.ndarray(_checks.OBS_SHAPE, np.uint8, obs_bytes), {"state": state}

    def step(self, action):
        a = _checks.check_action(action, "the car")
        obs_bytes, rewards, terminated, truncated, state = _checks.exclusive(self._core.step, a)
        obs = np.ndarray(_checks.OBS_SHAPE, np.uint8, obs_bytes)
        return obs, float(rewards[0]), terminated, truncated, {"state": state}

    def render(self):
        """``render_mode="rgb_array"``: the top-down view, a (400, 400, 3) uint8 array."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        buf = _checks.exclusive(self._core.render_topdown, RENDER_SIZE)
        return np.frombuffer(buf, np.uint8).reshape(RENDER_SIZE, RENDER_SIZE, 3)

    @property
    def track(self):
        """The current track (see ``MultiCarRacingParallelEnv.track``)."""
        t = self._core.track()
        t["points"] = np.array(t["points"], dtype=np.float64).reshape(-1, 4)
        return t


def register():
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="mcr_bench._gym:MultiCarRacingEnv", kwargs={"num_agents": 1})
