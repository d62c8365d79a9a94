"""VectorEnv: thread-count independence, the seed derivation, and next-step auto-reset."""

from __future__ import annotations

import numpy as np
import pytest

import mcr_bench


def _run(threads, steps=120, num_envs=4, max_steps=50):
    v = mcr_bench.VectorEnv(num_envs, num_agents=2, max_steps=max_steps, threads=threads)
    rng = np.random.default_rng(0)
    obs, infos = v.reset(seed=9)
    out = [obs.copy()]
    for _ in range(steps):
        a = rng.uniform([-1, 0, 0], [1, 1, 0.1], (num_envs, 2, 3)).astype(np.float32)
        obs, rew, term, trunc, infos = v.step(a)
        out += [obs.copy(), rew.copy(), term.copy(), trunc.copy(), infos["returns"].copy()]
    return out


def test_one_and_two_threads_identical():
    a, b = _run(1), _run(2)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.dtype == y.dtype and np.array_equal(x, y)
    assert mcr_bench.VectorEnv(2, threads=2).threads == 2


def test_shapes_and_dtypes():
    v = mcr_bench.VectorEnv(3, num_agents=2)
    obs, infos = v.reset(seed=0)
    assert obs.shape == (3, 2, 96, 96, 3) and obs.dtype == np.uint8 and obs.flags.writeable
    obs, rew, term, trunc, infos = v.step(np.zeros((3, 2, 3), np.float32))
    assert rew.shape == (3, 2) and rew.dtype == np.float32
    assert term.shape == trunc.shape == (3,) and term.dtype == bool
    assert infos["tiles_visited"].shape == (3, 2) and infos["_tiles_visited"].all()
    assert v.observation_space.shape == (3, 2, 96, 96, 3)
    assert v.action_space.shape == (3, 2, 3)


def test_env_i_is_parallel_env_seeded_with_env_seed():
    S, n, steps = 21, 3, 40
    v = mcr_bench.VectorEnv(n, num_agents=2, start_order="identity")
    vobs, _ = v.reset(seed=S)
    rng = np.random.default_rng(1)
    acts = rng.uniform([-1, 0, 0], [1, 1, 0.1], (steps, n, 2, 3)).astype(np.float32)
    vec_obs = [vobs]
    for s in range(steps):
        vec_obs.append(v.step(acts[s])[0])
    for i in range(n):
        e = mcr_bench.parallel_env(num_agents=2, start_order="identity")
        obs, _ = e.reset(seed=mcr_bench.env_seed(S, i))
        assert np.array_equal(np.stack([obs["car_0"], obs["car_1"]]), vec_obs[0][i])
        for s in range(steps):
            obs, *_ = e.step({"car_0": acts[s, i, 0], "car_1": acts[s, i, 1]})
            assert np.array_equal(np.stack([obs["car_0"], obs["car_1"]]), vec_obs[s + 1][i]), (i, s)
    assert mcr_bench.env_seed(S, 0) != mcr_bench.env_seed(S, 1)


def test_next_step_autoreset():
    v = mcr_bench.VectorEnv(2, num_agents=2, max_steps=5)
    v.reset(seed=4)
    a = np.tile(np.array([0.0, 1.0, 0.0], np.float32), (2, 2, 1))
    for k in range(5):
        obs, rew, term, trunc, infos = v.step(a)
    assert trunc.all() and not term.any() and (infos["step"] == 5).all()
    last = obs.copy()
    obs, rew, term, trunc, infos = v.step(np.full((2, 2, 3), 0.5, np.float32))
    assert infos["reset"].all() and (infos["step"] == 0).all()
    assert (rew == 0).all() and not term.any() and not trunc.any()
    assert not np.array_equal(obs, last)
    # The reset continues each env's streams: env i's next race is parallel_env's second race.
    e = mcr_bench.parallel_env(num_agents=2)
    e.reset(seed=mcr_bench.env_seed(4, 1))
    o2, _ = e.reset()
    assert np.array_equal(np.stack([o2["car_0"], o2["car_1"]]), obs[1])
    obs, rew, term, trunc, infos = v.step(a)
    assert not infos["reset"].any() and (infos["step"] == 1).all()


def test_reset_with_a_list_of_seeds():
    v = mcr_bench.VectorEnv(2, num_agents=1)
    obs, _ = v.reset(seed=[5, 5])
    assert np.array_equal(obs[0], obs[1])
    with pytest.raises(ValueError, match="one int per env"):
        v.reset(seed=[1, 2, 3])
