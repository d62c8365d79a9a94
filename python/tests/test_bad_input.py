"""Every bad input is a Python exception that says what is valid, and a rejected step changes nothing."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import mcr_bench
from mcr_bench import AgentSpecError, EpisodeOverError, InvalidActionError, RustPanicError

GOOD = np.array([0.1, 0.8, 0.0], np.float32)


def _fresh(**kw):
    env = mcr_bench.parallel_env(num_agents=2, **kw)
    env.reset(seed=3)
    return env


BAD_ACTIONS = [
    ({"car_0": np.zeros(2, np.float32), "car_1": GOOD}, "shape"),
    ({"car_0": np.zeros((3, 1), np.float32), "car_1": GOOD}, "shape"),
    ({"car_0": np.zeros(3, np.complex64), "car_1": GOOD}, "dtype"),
    ({"car_0": np.array(["a", "b", "c"]), "car_1": GOOD}, "dtype"),
    ({"car_0": [True, False, True], "car_1": GOOD}, "dtype"),
    ({"car_0": None, "car_1": GOOD}, "dtype"),
    ({"car_0": np.array([np.nan, 1, 0], np.float32), "car_1": GOOD}, "NaN"),
    ({"car_0": GOOD, "car_1": np.array([0, np.inf, 0])}, "NaN or infinity"),
    ({"car_0": np.array([1.5, 0.5, 0.0], np.float32), "car_1": GOOD}, r"steer = 1.5, outside \[-1, 1\]"),
    ({"car_0": GOOD, "car_1": [0.0, 0.5, -0.1]}, r"brake = -0.1, outside \[0, 1\]"),
    ({"car_0": GOOD, "car_7": GOOD}, "unknown agent 'car_7'"),
    ({"car_0": GOOD, "car_1": GOOD, "car_2": GOOD}, "unknown agent 'car_2'"),
    ({"car_0": GOOD}, "no action for car_1"),
    ([GOOD, GOOD], "must be a dict"),
]


@pytest.mark.parametrize("actions,message", BAD_ACTIONS)
def test_bad_actions_raise_and_change_nothing(actions, message):
    env = _fresh()
    env.step({"car_0": GOOD, "car_1": GOOD})
    before = env.race_state()
    with pytest.raises(InvalidActionError, match=message) as e:
        env.step(actions)
    assert isinstance(e.value, ValueError)
    assert env.race_state() == before
    # The next good step is the one a never-rejected env takes.
    ref = _fresh()
    ref.step({"car_0": GOOD, "car_1": GOOD})
    a = env.step({"car_0": GOOD, "car_1": GOOD})
    b = ref.step({"car_0": GOOD, "car_1": GOOD})
    assert np.array_equal(a[0]["car_0"], b[0]["car_0"]) and a[1] == b[1] and a[4] == b[4]


def test_step_after_the_end_and_before_reset():
    env = mcr_bench.parallel_env(num_agents=2, max_steps=3)
    with pytest.raises(EpisodeOverError, match="reset"):
        env.step({"car_0": GOOD, "car_1": GOOD})
    env.reset(seed=0)
    for _ in range(3):
        *_, truncs, _ = env.step({"car_0": GOOD, "car_1": GOOD})
    assert all(truncs.values()) and env.agents == []
    with pytest.raises(EpisodeOverError, match="ended") as e:
        env.step({"car_0": GOOD, "car_1": GOOD})
    assert isinstance(e.value, RuntimeError)
    g = gymnasium.make(mcr_bench.ENV_ID, num_agents=1, max_steps=2).unwrapped
    g.reset(seed=0)
    g.step(GOOD)
    g.step(GOOD)
    with pytest.raises(EpisodeOverError, match="time limit"):
        g.step(GOOD)


def test_gym_env_bad_action_changes_nothing():
    g = mcr_bench.MultiCarRacingEnv(max_steps=50)
    g.reset(seed=1)
    g.step(GOOD)
    before = g._core.state()
    for bad in (np.zeros(4), np.array([0, np.nan, 0]), "steer", np.array([0.0, 2.0, 0.0])):
        with pytest.raises(InvalidActionError):
            g.step(bad)
    assert g._core.state() == before


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"num_agents": 0}, "num_agents must be an int in \\[1, 64\\]"),
        ({"num_agents": 65}, "num_agents"),
        ({"num_agents": 2.0}, "num_agents"),
        ({"num_agents": True}, "num_agents"),
        ({"max_steps": 0}, "max_steps"),
        ({"direction": "up"}, "direction must be one of None, 'ccw', 'cw'"),
        ({"start_order": "shuffled"}, "start_order"),
        ({"render_mode": "human"}, "render_mode must be one of None, 'rgb_array'"),
    ],
)
def test_bad_env_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        mcr_bench.parallel_env(**kwargs)


def test_bad_gym_and_vector_arguments():
    with pytest.raises(ValueError, match="drives one car"):
        gymnasium.make(mcr_bench.ENV_ID, num_agents=2)
    with pytest.raises(ValueError, match="num_envs"):
        mcr_bench.VectorEnv(0)
    with pytest.raises(ValueError, match="threads"):
        mcr_bench.VectorEnv(2, threads=0)


def test_a_vector_env_too_big_for_memory_is_a_memory_error_before_allocating():
    from mcr_bench import _core

    with pytest.raises(MemoryError, match=r"needs about 45\.9 GB \(0\.70 MB per env\), and this machine has 8\.0 GB available: use at most 11428 envs"):
        _core._fits_in_memory(65536, 2, 8 * 10**9)
    _core._fits_in_memory(1000, 2, 8 * 10**9)
    _core._fits_in_memory(65536, 2, None)  # no /proc/meminfo: no estimate to refuse by
    # End to end where this machine is smaller than the largest VectorEnv (most machines).
    avail = next(int(l.split()[1]) * 1024 for l in open("/proc/meminfo") if l.startswith("MemAvailable:"))
    if 65536 * (400_000 + 150_000 * 8) > avail:
        with pytest.raises(MemoryError, match="use at most"):
            mcr_bench.VectorEnv(65536, num_agents=8)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, "7", [1]])
def test_bad_seeds(seed):
    env = mcr_bench.parallel_env()
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)


def test_unknown_agent_in_spaces():
    env = mcr_bench.parallel_env(num_agents=2)
    with pytest.raises(ValueError, match="unknown agent 'car_2'; the agents are car_0, car_1"):
        env.observation_space("car_2")
    with pytest.raises(ValueError, match="unknown agent"):
        env.action_space(0)


def test_vector_bad_actions_change_nothing():
    v = mcr_bench.VectorEnv(2, num_agents=2, threads=1)
    with pytest.raises(EpisodeOverError, match="before reset"):
        v.step(np.zeros((2, 2, 3), np.float32))
    v.reset(seed=0)
    good = np.tile(GOOD, (2, 2, 1))
    v.step(good)
    bad_nan = good.copy()
    bad_nan[1, 0, 2] = np.nan
    bad_box = good.copy()
    bad_box[1, 1, 0] = -1.5
    for bad, message in (
        (np.zeros((2, 3), np.float32), "shape"),
        (np.zeros((2, 2, 3), np.complex128), "dtype"),
        (bad_nan, r"actions\[1, 0\] has a non-finite brake"),
        (bad_box, r"actions\[1, 1\] has steer = -1.5, outside \[-1, 1\]"),
    ):
        with pytest.raises(InvalidActionError, match=message):
            v.step(bad)
    ref = mcr_bench.VectorEnv(2, num_agents=2, threads=1)
    ref.reset(seed=0)
    ref.step(good)
    a, b = v.step(good), ref.step(good)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize(
    "spec,message",
    [
        ("rnadom", "unknown agent `rnadom`; valid agents:"),
        ("pure-pursuit:kk=3", "no parameter `kk`; valid parameters: .*gain \\(default 2\\)"),
        ("random:seed=x", "must be a non-negative integer"),
        ("", "has no name"),
        ("checkpoint:/nonexistent/run", "nonexistent"),
    ],
)
def test_bad_agent_specs(spec, message):
    with pytest.raises(AgentSpecError, match=message) as e:
        mcr_bench.Agent(spec)
    assert isinstance(e.value, ValueError)
    with pytest.raises(AgentSpecError, match=message):
        mcr_bench.race([spec, "racer"], 0, max_steps=5)


def test_bad_agent_use():
    env = _fresh()
    obs, infos = env.reset(seed=0)
    racer = mcr_bench.Agent("racer")
    with pytest.raises(RuntimeError, match="call reset"):
        racer.act(obs["car_0"], infos["car_0"]["state"])
    with pytest.raises(ValueError, match="pass env="):
        racer.reset(0, 0, 2)
    with pytest.raises(ValueError, match="car must be an int in \\[0, 1\\]"):
        racer.reset(0, 2, 2, env=env)
    with pytest.raises(ValueError, match="num_agents=3 but the env has 2 cars"):
        racer.reset(0, 0, 3, env=env)
    with pytest.raises(ValueError, match="mcr_bench env"):
        racer.reset(0, 0, 2, env=object())
    racer.reset(0, 0, 2, env=env)
    with pytest.raises(ValueError, match="reads the privileged state"):
        racer.act(obs["car_0"])
    with pytest.raises(ValueError, match='has no key "cars"'):
        racer.act(obs["car_0"], {"step": 0})
    with pytest.raises(ValueError, match=r"\(96, 96, 3\) uint8"):
        racer.act(obs["car_0"][:50], infos["car_0"]["state"])
    a = racer.act(obs["car_0"], infos["car_0"]["state"])
    assert a.shape == (3,) and a.dtype == np.float32
    rnd = mcr_bench.Agent("random:seed=1")
    rnd.reset(5, 1, 2)  # pixel-only agents need no env
    assert rnd.act(obs["car_1"]).shape == (3,)


def test_bad_race_arguments_and_callables():
    with pytest.raises(ValueError, match="must be a list"):
        mcr_bench.race("racer,random", 0)
    with pytest.raises(ValueError, match="direction"):
        mcr_bench.race(["racer"], 0, direction="left")
    with pytest.raises(ValueError, match="agents\\[1\\] must be"):
        mcr_bench.race(["racer", 3], 0)

    def broken(obs, state):
        raise KeyError("my policy broke")

    with pytest.raises(KeyError, match="my policy broke"):
        mcr_bench.race(["racer", broken], 0, max_steps=20)

    def nan_policy(obs, state):
        return [float("nan"), 0, 0]

    with pytest.raises(InvalidActionError, match=r"car 1 \(python:nan_policy\)"):
        mcr_bench.race(["racer", nan_policy], 0, max_steps=20)


def test_rust_panic_becomes_an_exception():
    from mcr_bench import _core

    with pytest.raises(RustPanicError, match="deliberate panic") as e:
        _core._panic_for_tests()
    assert isinstance(e.value, RuntimeError)


def test_an_external_agent_leaves_the_interpreters_signals_alone():
    """Ctrl-C stays KeyboardInterrupt, and a user's SIGTERM handler keeps running, with an external agent alive."""
    import os
    import pathlib
    import signal
    import sys

    script = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "external_agent.py"
    seen = []
    old_term = signal.signal(signal.SIGTERM, lambda sig, frame: seen.append(sig))
    try:
        agent = mcr_bench.Agent(f"external:{sys.executable} {script}")
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100):  # the handler runs at the next bytecode boundary
                pass
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(100):
            pass
        assert seen == [signal.SIGTERM]
        del agent
    finally:
        signal.signal(signal.SIGTERM, old_term)


def test_labels_out_of_range_callables_and_threads_say_what_happened():
    import threading

    assert mcr_bench.Agent("lbl@racer").spec == "racer"  # LABEL@SPEC, as the CLI and race() take it

    def mine(obs, state):
        return [3.0, 0.0, 0.0]

    with pytest.raises(InvalidActionError, match=r"agent `python:mine` \(car 0\).*steer = 3"):
        mcr_bench.race([mine, "racer"], 0, max_steps=5)

    v = mcr_bench.VectorEnv(64, num_agents=2)
    v.reset(seed=0)
    act = np.tile(GOOD, (64, 2, 1))
    stop = threading.Event()

    def busy():
        while not stop.is_set():
            v.step(act)

    t = threading.Thread(target=busy)
    t.start()
    try:
        with pytest.raises(RuntimeError, match="in use by another thread: an env is not thread-safe"):
            for _ in range(2000):
                v.step(act)
    finally:
        stop.set()
        t.join()
