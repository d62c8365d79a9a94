"""Python drives the same Rust env: observations, tracks and races equal the harness's, bit for bit."""

from __future__ import annotations

import csv
import hashlib
import io
import json

import numpy as np
import pytest

import mcr_bench


def _actions(steps: int, cars: int, seed: int) -> np.ndarray:
    """Random actions in the box (float32, as the action space samples), gas biased up so the cars
    drive and touch tiles."""
    rng = np.random.default_rng(seed)
    a = rng.uniform([-1, 0, 0], [1, 1, 0.2], size=(steps, cars, 3)).astype(np.float32)
    a[:, :, 1] = np.maximum(a[:, :, 1], 0.4)
    return a


@pytest.mark.parametrize(
    "seed,direction,start_order", [(7, "ccw", "identity"), (11, "cw", "random")]
)
def test_observation_hashes_equal_harness_trace(harness, tmp_path, seed, direction, start_order):
    steps, cars = 200, 2
    acts = _actions(steps, cars, seed)
    path = tmp_path / "actions.csv"
    with open(path, "w") as f:
        f.write("car,steer,gas,brake\n")
        for s in range(steps):
            for c in range(cars):
                # repr of a float64 round-trips exactly; the harness parses it to the same f64.
                f.write(f"{c},{','.join(repr(float(v)) for v in acts[s, c])}\n")
    out = harness(
        "trace", "--seed", str(seed), "--agents", str(cars), "--actions", str(path), "--csv",
        "--observations-hash", "--direction", direction, "--start-order", start_order,
    )
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == steps * cars

    env = mcr_bench.parallel_env(num_agents=cars, direction=direction, start_order=start_order)
    env.reset(seed=seed)
    for s in range(steps):
        obs, rew, term, trunc, infos = env.step({f"car_{c}": acts[s, c] for c in range(cars)})
        for c in range(cars):
            row = rows[s * cars + c]
            a = f"car_{c}"
            car = infos[a]["state"]["cars"][c]
            assert int(row["step"]) == s + 1
            assert hashlib.sha256(obs[a].tobytes()).hexdigest() == row["obs_hash"], f"step {s + 1} car {c}"
            assert rew[a] == float(row["reward"])
            assert car["position"] == [float(row["x"]), float(row["y"])]
            assert car["angle"] == float(row["angle"])
            assert car["tiles_visited"] == int(row["tiles"])
            assert term[a] == (row["terminated"] == "true")
    assert max(int(r["tiles"]) for r in rows) > 5, "the cars should have driven over tiles"


def test_tracks_equal_golden(golden_dir):
    golden = json.loads((golden_dir / "tracks.json").read_text())["tracks"]
    assert len(golden) >= 10
    env = mcr_bench.parallel_env(num_agents=1)
    for g in golden:
        env.reset(seed=g["seed"])
        t = env.track
        assert t["n_tiles"] == g["n_tiles"]
        assert t["attempts"] == g["attempts"]
        assert t["n_kerb_quads"] == g["n_kerb_quads"]
        p = t["points"]
        assert p.shape == (g["n_tiles"], 4)
        for key, row in (("track0", p[0]), ("track1", p[1]), ("track_last", p[-1])):
            np.testing.assert_allclose(row, g[key], rtol=0, atol=1e-9, err_msg=f"seed {g['seed']} {key}")
        # numpy's pairwise sums, as the golden file's were computed.
        for key, col in (("sum_x", 2), ("sum_y", 3), ("sum_beta", 1)):
            assert abs(np.sum(p[:, col]) - g[key]) < 1e-9, f"seed {g['seed']} {key}"


def _harness_race(harness, agents, track_seed, max_steps, direction="ccw", start_order="identity"):
    return json.loads(
        harness(
            "race", "--track-seed", str(track_seed), "--agents", agents, "--max-steps", str(max_steps),
            "--direction", direction, "--start-order", start_order, "--json",
        )
    )


@pytest.mark.parametrize("track_seed", [0, 5])
def test_race_function_equals_harness_race(harness, track_seed):
    want = _harness_race(harness, "racer,pure-pursuit:k=6,gain=2", track_seed, 400)
    got = mcr_bench.race(["racer", "pure-pursuit:k=6,gain=2"], track_seed, max_steps=400)
    assert got == want
    want = _harness_race(harness, "a@racer,random:seed=2", track_seed, 150, "random", "random")
    got = mcr_bench.race(["a@racer", mcr_bench.Agent("random:seed=2")], track_seed, 150, "random", "random")
    assert got == want


def test_agent_racer_driven_from_python_equals_harness_race(harness):
    """Agent("racer") in a Python loop over parallel_env: the harness's race to the last bit."""
    track_seed, max_steps = 3, 500
    want = _harness_race(harness, "racer,racer", track_seed, max_steps)
    env = mcr_bench.parallel_env(num_agents=2, max_steps=max_steps, direction="ccw", start_order="identity")
    obs, infos = env.reset(seed=track_seed)
    agents = [mcr_bench.Agent("racer") for _ in range(2)]
    for c, ag in enumerate(agents):
        # harness race --seed 0 gives car c the agent seed agent_seed(0, 0, 0, c).
        ag.reset(mcr_bench.agent_seed(0, 0, 0, c), c, 2, env=env)
    totals = [0.0, 0.0]
    steps = 0
    while env.agents:
        actions = {
            f"car_{c}": ag.act(obs[f"car_{c}"], infos[f"car_{c}"]["state"], dtype=np.float64)
            for c, ag in enumerate(agents)
        }
        obs, rew, term, trunc, infos = env.step(actions)
        steps += 1
        for c in range(2):
            totals[c] += rew[f"car_{c}"]
    state = infos["car_0"]["state"]
    assert steps == want["steps"]
    for c in range(2):
        assert totals[c] == want["cars"][c]["total_reward"]
        assert state["cars"][c]["returns"] == want["cars"][c]["total_reward"]
        assert state["cars"][c]["tiles_visited"] == want["cars"][c]["tiles"]
        assert state["cars"][c]["total_reward"] == want["cars"][c]["env_score"]
    assert want["cars"][0]["tiles"] > 50


def test_race_with_python_callables():
    calls = []

    def straight(observation, state):
        assert observation.shape == (96, 96, 3) and observation.dtype == np.uint8
        calls.append(state["step"])
        return [0.0, 0.5, 0.0]

    r1 = mcr_bench.race([straight, "racer"], 2, max_steps=60)
    r2 = mcr_bench.race([straight, "racer"], 2, max_steps=60)
    assert r1 == r2
    assert r1["steps"] == 60 and r1["cars"][0]["agent"] == "python:straight"
    assert calls[:3] == [0, 1, 2]
    assert set(r1) == {"steps", "winner", "winner_agent", "direction", "n_tiles", "track_seed", "cars"}
