"""Trained agents in-process: a `smoke` training by the harness, raced from Python as
`checkpoint:DIR` and `checkpoint:DIR@N`, equal to `harness race` of the same specs."""

from __future__ import annotations

import json

import numpy as np
import pytest

import mcr_bench


@pytest.fixture(scope="module")
def trained(harness, tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "joint-s0"
    harness("train", "--method", "joint", "--preset", "smoke", "--seed", "0", "--out", str(out), "--set", "races=1")
    return out


def test_checkpoint_agent_acts_and_races_as_in_the_harness(harness, trained):
    spec = f"checkpoint:{trained}"
    agent = mcr_bench.Agent(spec)
    assert not agent.uses_state and agent.uses_pixels
    env = mcr_bench.parallel_env(num_agents=2, direction="ccw", start_order="identity")
    obs, infos = env.reset(seed=1)
    agent.reset(7, 0, 2)
    a = agent.act(obs["car_0"], all_observations=[obs["car_0"], obs["car_1"]], prev_actions=np.zeros((2, 3)))
    assert a.shape == (3,) and a.dtype == np.float32 and np.isfinite(a).all()

    for s in (spec, f"{spec}@1"):
        want = json.loads(
            harness("race", "--track-seed", "1", "--agents", f"{s},random", "--max-steps", "60",
                    "--direction", "ccw", "--start-order", "identity", "--json")
        )
        assert mcr_bench.race([s, "random"], 1, max_steps=60) == want

    with pytest.raises(mcr_bench.AgentSpecError, match="no checkpoint after 99 races"):
        mcr_bench.Agent(f"{spec}@99")


@pytest.mark.parametrize("spec", ["baseline:dlc", "baseline:joint:s0", "baseline:individual:s0"])
def test_committed_baselines_race_as_in_the_harness(harness, spec):
    """The committed trained agents (results/reference/quick/agents/) need no training."""
    want = json.loads(
        harness("race", "--track-seed", "3", "--agents", f"{spec},racer", "--max-steps", "150",
                "--direction", "ccw", "--start-order", "identity", "--json")
    )
    assert mcr_bench.race([spec, "racer"], 3, max_steps=150) == want


def test_bad_baseline_specs_say_what_exists():
    with pytest.raises(mcr_bench.AgentSpecError, match="individual, joint, dlc"):
        mcr_bench.Agent("baseline:dreamer")
    with pytest.raises(mcr_bench.AgentSpecError, match="no seed"):
        mcr_bench.Agent("baseline:dlc:s9")
