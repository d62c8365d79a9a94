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


@pytest.mark.parametrize("spec", ["baseline:dlc", "baseline:joint:s0", "baseline:individual:s0",
                                  "baseline:quick:joint:s2", "baseline:long:dlc:s0"])
def test_committed_baselines_race_as_in_the_harness(harness, spec):
    """The committed trained agents (results/reference/{quick,long}/agents/) need no training."""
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
    with pytest.raises(mcr_bench.AgentSpecError, match="no baseline set .*quick.*long"):
        mcr_bench.Agent("baseline:medium:dlc")


def _rewritten_weights(tmp_path, edit_meta=None, edit_values=None):
    """A copy of a committed weights file with its metadata or one tensor's values edited."""
    import pathlib
    import struct

    src = pathlib.Path(__file__).resolve().parents[2] / "results/reference/quick/agents/individual-s0.safetensors"
    b = bytearray(src.read_bytes())
    n = struct.unpack("<Q", b[:8])[0]
    header = json.loads(b[8 : 8 + n])
    data = b[8 + n :]
    if edit_meta:
        meta = json.loads(header["__metadata__"]["mcr_dlc"])
        edit_meta(meta)
        header["__metadata__"]["mcr_dlc"] = json.dumps(meta)
    if edit_values:
        edit_values(header, data)
    h = json.dumps(header).encode()
    h += b" " * (-len(h) % 8)
    out = tmp_path / "edited.safetensors"
    out.write_bytes(struct.pack("<Q", len(h)) + h + bytes(data))
    return f"checkpoint:{out}"


def test_hostile_weights_files_are_errors_not_crashes(tmp_path):
    """Sizes in the metadata are checked before anything is allocated, and NaN parameters are refused."""
    import struct

    def huge(meta):
        meta["config"]["deter"] = 100_000_000

    with pytest.raises(mcr_bench.AgentSpecError, match="deter must be at most 2048"):
        mcr_bench.Agent(_rewritten_weights(tmp_path, edit_meta=huge))

    def plausible(meta):
        meta["config"]["deter"] = 1000

    with pytest.raises(mcr_bench.AgentSpecError, match="config.deter = 1000 does not match tensor"):
        mcr_bench.Agent(_rewritten_weights(tmp_path, edit_meta=plausible))

    def nan(header, data):
        start = header["actor.mlp.layers.0.weight"]["data_offsets"][0]
        data[start + 8 : start + 12] = struct.pack("<f", float("nan"))

    with pytest.raises(mcr_bench.AgentSpecError,
                       match=r"edited\.safetensors.*tensor actor.mlp.layers.0.weight holds NaN at element 2"):
        mcr_bench.Agent(_rewritten_weights(tmp_path, edit_values=nan))

    def infinite(header, data):
        start = header["world.rssm.gru.hidden.weight"]["data_offsets"][0]
        data[start : start + 4] = struct.pack("<f", float("-inf"))

    with pytest.raises(mcr_bench.AgentSpecError,
                       match=r"edited\.safetensors.*tensor world.rssm.gru.hidden.weight holds -inf at element 0"):
        mcr_bench.Agent(_rewritten_weights(tmp_path, edit_values=infinite))
