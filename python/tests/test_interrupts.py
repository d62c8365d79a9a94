"""Signals during long calls: Ctrl-C ends `race()` and `compare()` at their next step or race,
a user's handler runs while they work, and a `VectorEnv` step that Ctrl-C lands in finishes and
hands its result over on the exception instead of being applied unseen."""

from __future__ import annotations

import fcntl
import os
import signal
import threading
import time

import numpy as np
import pytest

import mcr_bench

# Two pixel-reading agents for 20,000 steps: about 14 s on a 2-core machine, uninterrupted.
LONG_RACE = dict(agents=["baseline:dlc", "baseline:joint"], track_seed=0, max_steps=20000)


def signal_after(seconds: float, sig=signal.SIGINT) -> threading.Timer:
    t = threading.Timer(seconds, os.kill, (os.getpid(), sig))
    t.start()
    return t


def test_ctrl_c_ends_a_race_at_its_next_step():
    first = mcr_bench.race(LONG_RACE["agents"], 0, max_steps=200)
    signal_after(0.5)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        mcr_bench.race(**LONG_RACE)
    elapsed = time.monotonic() - t0
    # The interrupt ends the race within a few of its steps, not after its 20,000.
    assert elapsed < 5.0, f"KeyboardInterrupt came {elapsed:.1f} s after the call"
    # Nothing is left behind: the next race is the same as before.
    assert mcr_bench.race(LONG_RACE["agents"], 0, max_steps=200) == first


def test_a_users_signal_handler_runs_while_a_race_works():
    ran = []
    old = signal.signal(signal.SIGUSR1, lambda *_: ran.append(time.monotonic()))
    try:
        signal_after(0.3, signal.SIGUSR1)
        r = mcr_bench.race(LONG_RACE["agents"], 0, max_steps=3000)
        end = time.monotonic()
    finally:
        signal.signal(signal.SIGUSR1, old)
    assert r["steps"] == 3000
    assert len(ran) == 1 and ran[0] < end - 0.2, "the handler ran only when the race ended"


def test_ctrl_c_ends_a_comparison_before_its_next_race(tmp_path):
    signal_after(1.0)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        mcr_bench.compare({"pp": "pure-pursuit"}, seeds=[0], races_per_pairing=20, out=tmp_path / "c")
    assert time.monotonic() - t0 < 10.0
    # The races that finished are kept, whole (two rows each), no temp file is left, and no lock
    # is held.
    races = (tmp_path / "c" / "s0" / "races.csv").read_text().splitlines()
    assert races[0].startswith("race,") and len(races) % 2 == 1
    assert not list((tmp_path / "c").glob("**/.*.tmp"))
    for lock in (tmp_path / "c").glob("**/.lock"):
        with open(lock) as f:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)


def test_ctrl_c_during_a_vector_step_hands_over_the_finished_step():
    env = mcr_bench.VectorEnv(256, 2, threads=1)
    actions = np.tile(np.array([0.0, 0.5, 0.0], np.float32), (256, 2, 1))
    for attempt in range(20):
        env.reset(seed=attempt)
        env.step(actions)
        # SIGINT 5 ms into a step of about 30 ms or more: it lands while the envs step.
        signal.setitimer(signal.ITIMER_REAL, 0.005)
        old = signal.signal(signal.SIGALRM, signal.default_int_handler)
        try:
            env.step(actions)
        except KeyboardInterrupt as e:
            if not hasattr(e, "step_result"):
                continue  # it landed outside the core step (in Python code), try again
            obs, rewards, terminated, truncated, infos = e.step_result
            assert obs.shape == (256, 2, 96, 96, 3) and rewards.shape == (256, 2)
            assert (infos["step"] == 2).all()
            # The next step is step 3: no step was applied unseen.
            _, _, _, _, infos = env.step(actions)
            assert (infos["step"] == 3).all()
            return
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
    pytest.fail("no SIGINT landed inside a step in 20 attempts")
