"""The PettingZoo and Gymnasium API checks, run on the package's envs."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import mcr_bench


def test_parallel_api():
    parallel_api_test(mcr_bench.parallel_env(num_agents=2), num_cycles=1000)


def test_parallel_api_one_and_three_cars():
    parallel_api_test(mcr_bench.parallel_env(num_agents=1, max_steps=200), num_cycles=300)
    parallel_api_test(mcr_bench.parallel_env(num_agents=3, max_steps=200), num_cycles=300)


def test_parallel_seed():
    parallel_seed_test(lambda: mcr_bench.parallel_env(num_agents=2, max_steps=300), num_cycles=300)


def test_aec_api():
    api_test(mcr_bench.env(num_agents=2), num_cycles=1000)


def test_gymnasium_check_env():
    env = gymnasium.make(mcr_bench.ENV_ID, num_agents=1)
    check_env(env.unwrapped)
    env.close()
    env = gymnasium.make(mcr_bench.ENV_ID, num_agents=1, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.close()


def test_gymnasium_make_steps_and_splits_terminated_truncated():
    env = gymnasium.make(mcr_bench.ENV_ID, num_agents=1, max_steps=5)
    obs, info = env.reset(seed=3)
    assert obs.shape == (96, 96, 3) and obs.dtype == np.uint8 and obs.flags.writeable
    assert env.observation_space == gymnasium.spaces.Box(0, 255, (96, 96, 3), np.uint8)
    assert env.action_space == gymnasium.spaces.Box(
        np.array([-1, 0, 0], np.float32), np.array([1, 1, 1], np.float32), dtype=np.float32
    )
    for k in range(5):
        obs, r, term, trunc, info = env.step(np.array([0.0, 1.0, 0.0], np.float32))
        assert isinstance(r, float) and term is False
        assert trunc is (k == 4)
    assert info["state"]["step"] == 5


def test_spaces_and_agents():
    env = mcr_bench.parallel_env(num_agents=3)
    assert env.possible_agents == ["car_0", "car_1", "car_2"]
    assert env.observation_space("car_1") is env.observation_space("car_1")
    assert env.observation_space("car_2") == gymnasium.spaces.Box(0, 255, (96, 96, 3), np.uint8)
    box = env.action_space("car_0")
    assert box.dtype == np.float32
    assert box.low.tolist() == [-1, 0, 0] and box.high.tolist() == [1, 1, 1]
    obs, infos = env.reset(seed=1)
    assert env.agents == env.possible_agents
    assert set(obs) == set(infos) == set(env.agents)
    st = infos["car_0"]["state"]
    assert len(st["cars"]) == 3 and st["direction"] in ("ccw", "cw")
    car = st["cars"][2]
    for k in ("position", "angle", "velocity", "speed", "tiles_visited", "wheel_on_road", "start_slot"):
        assert k in car
    assert isinstance(car["position"][0], float) and isinstance(car["tiles_visited"], int)


def test_render_rgb_array():
    env = mcr_bench.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (400, 400, 3) and img.dtype == np.uint8 and img.std() > 0
    with pytest.warns(UserWarning, match="render_mode"):
        assert mcr_bench.parallel_env().render() is None


@pytest.mark.parametrize("direction", ["ccw", "cw"])
def test_direction_and_start_order_options(direction):
    env = mcr_bench.parallel_env(num_agents=2, direction=direction, start_order="identity")
    for seed in range(4):
        _, infos = env.reset(seed=seed)
        st = infos["car_0"]["state"]
        assert st["direction"] == direction == env.direction
        assert [c["start_slot"] for c in st["cars"]] == [0, 1]


def test_every_action_form_steps_alike():
    """ndarrays of float32/float64/int (the fast path), lists and tuples (the checked path) give
    the same step."""
    forms = [
        lambda a: np.asarray(a, np.float32),
        lambda a: np.asarray(a, np.float64),
        lambda a: list(a),
        lambda a: tuple(a),
    ]
    acts = [[0.0, 1.0, 0.0], [1.0, 0.0, 1.0]]
    results = []
    for f in forms:
        env = mcr_bench.parallel_env(num_agents=2, max_steps=10)
        env.reset(seed=2)
        results.append(env.step({"car_0": f(acts[0]), "car_1": f(acts[1])}))
    ints = mcr_bench.parallel_env(num_agents=2, max_steps=10)
    ints.reset(seed=2)
    results.append(ints.step({"car_0": np.array([0, 1, 0]), "car_1": np.array([1, 0, 1])}))
    for r in results[1:]:
        assert r[1] == results[0][1] and r[4] == results[0][4]
        assert all(np.array_equal(r[0][a], results[0][0][a]) for a in ("car_0", "car_1"))
    with pytest.raises(mcr_bench.InvalidActionError, match="dtype bool"):
        ints.step({"car_0": np.array([True, False, True]), "car_1": np.zeros(3)})
