"""`mcr_bench.compare`: the tournaments and leaderboard of `harness compare`, with Python callables
raced in-process."""

from __future__ import annotations

import csv
import json
import sys
import textwrap

import pytest

import mcr_bench

# A policy on the privileged state alone, the same arithmetic in-process and behind the pipe.
POLICY = textwrap.dedent('''
    def steady(state, car):
        c = state["cars"][car]
        steer = max(-1.0, min(1.0, -0.3 * c["angular_velocity"]))
        return [steer, 0.4 if c["speed"] < 25.0 else 0.0, 0.0]
''')
namespace: dict = {}
exec(POLICY, namespace)
steady = namespace["steady"]

EXTERNAL = POLICY + textwrap.dedent('''
    import json, sys
    print(json.dumps({"name": "steady", "uses_pixels": False, "uses_state": True}), flush=True)
    for line in sys.stdin:
        msg = json.loads(line)
        if msg["type"] == "act":
            s, g, b = steady(msg["state"], msg["car"])
            print(json.dumps({"steer": s, "gas": g, "brake": b}), flush=True)
''')

SMALL = dict(seeds=[0], races_per_pairing=2, max_steps=200)


def test_a_callable_and_the_same_policy_behind_a_pipe_give_the_same_races(tmp_path):
    script = tmp_path / "steady.py"
    script.write_text(EXTERNAL)

    def mine(observation, state):
        assert observation.shape == (96, 96, 3)
        return steady(state, state["car"])

    inproc = mcr_bench.compare({"mine": mine}, out=tmp_path / "inproc", **SMALL)
    piped = mcr_bench.compare({"mine": f"external:{sys.executable} {script}"}, out=tmp_path / "piped", **SMALL)
    assert inproc == piped
    for f in ["s0/races.csv", "leaderboard.csv", "improvement.csv"]:
        assert (tmp_path / "inproc" / f).read_bytes() == (tmp_path / "piped" / f).read_bytes(), f
    assert sorted(r["agent"] for r in inproc) == ["dlc", "individual", "joint", "mine", "racer", "random"]
    assert (tmp_path / "inproc" / "index.html").is_file()


def test_the_same_leaderboard_as_the_harness_command(harness, tmp_path):
    board = mcr_bench.compare({"pp": "pure-pursuit", "r": mcr_bench.Agent("random:seed=3")},
                              out=tmp_path / "py", **SMALL)
    harness("compare", "--agent", "pp@pure-pursuit", "--agent", "r@random:seed=3", "--seeds", "0",
            "--races-per-pairing", "2", "--max-steps", "200", "--out", str(tmp_path / "cli"))
    for f in ["leaderboard.csv", "improvement.csv", "s0/races.csv"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    with open(tmp_path / "cli" / "leaderboard.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["agent"] for r in board] == [r["agent"] for r in rows]
    for got, want in zip(board, rows):
        assert list(got) == list(want)
        assert got["rank"] == int(want["rank"]) and got["races"] == int(want["races"])
        assert f"{got['elo']:.6f}" == want["elo"] and f"{got['win_ratio_lo']:.6f}" == want["win_ratio_lo"]
        assert got["cycle"] == want["cycle"]
    dlc = next(r for r in board if r["agent"] == "dlc")
    assert dlc["p_improve_vs_dlc"] is None and 0 <= dlc["p_improve_vs_joint"] <= 1


def test_bad_arguments_and_failing_callables_say_what_happened(tmp_path):
    with pytest.raises(ValueError, match="non-empty dict"):
        mcr_bench.compare({})
    with pytest.raises(ValueError, match="non-empty dict"):
        mcr_bench.compare(["racer"])
    with pytest.raises(ValueError, match="spec string, an Agent or a callable"):
        mcr_bench.compare({"x": 3})
    with pytest.raises(ValueError, match="without '@'"):
        mcr_bench.compare({"a@b": "racer"})
    with pytest.raises(ValueError, match="must be even"):
        mcr_bench.compare({"x": "racer"}, races_per_pairing=3)
    with pytest.raises(ValueError, match="list of baseline seeds"):
        mcr_bench.compare({"x": "racer"}, seeds="0")
    with pytest.raises(mcr_bench.AgentSpecError, match="unknown agent|no agent kind|not a known"):
        mcr_bench.compare({"x": "no-such-agent"}, **SMALL)
    with pytest.raises(RuntimeError, match="seeds 0..3"):
        mcr_bench.compare({"x": "racer"}, seeds=[7], races_per_pairing=2)
    with pytest.raises(RuntimeError, match="another label"):
        mcr_bench.compare({"dlc": "racer"}, **SMALL)
    with pytest.raises(ValueError, match="no baseline set \"medium\".*quick.*long"):
        mcr_bench.compare({"x": "racer"}, baselines="medium", **SMALL)

    def broken(observation, state):
        raise ZeroDivisionError("my policy divided by zero")

    with pytest.raises(ZeroDivisionError, match="my policy"):
        mcr_bench.compare({"b": broken}, out=tmp_path / "broken", **SMALL)

    def wild(observation, state):
        return [0.0, 2.0, 0.0]

    with pytest.raises(mcr_bench.InvalidActionError, match="agent `w` .*gas"):
        mcr_bench.compare({"w": wild}, out=tmp_path / "wild", **SMALL)

    def not_a_number(observation, state):
        return [float("nan"), 0.0, 0.0]

    with pytest.raises(mcr_bench.InvalidActionError, match=r"agent 'nan-policy' is \[nan, 0.0, 0.0\]: NaN"):
        mcr_bench.compare({"nan-policy": not_a_number}, out=tmp_path / "nan", **SMALL)


def test_the_long_baselines_race_by_name(tmp_path):
    """`baselines="long"` races the 500-race agents (results/reference/long/agents/)."""
    rows = mcr_bench.compare({"pp": "pure-pursuit"}, baselines="long", out=tmp_path / "long", **SMALL)
    assert sorted(r["agent"] for r in rows) == ["dlc", "individual", "joint", "pp", "racer", "random"]
    manifest = json.loads((tmp_path / "long" / "s0" / "run.json").read_text())
    specs = {a["label"]: a["spec"] for a in manifest["config"]["agents"]}
    assert specs["dlc"] == "baseline:long:dlc:s0", specs
