"""rliable's probability of improvement, with its stratified-bootstrap 95 % CI, on the fixed score
matrices of `experiments/src/leaderboard.rs`'s test: the independent computation that test checks
against (docs/statistics.md#probability-of-improvement).

Rows are runs (tracks), columns are tasks (seeds), as rliable lays out a score matrix.

    python3 -m venv /tmp/rlv && /tmp/rlv/bin/pip install rliable==1.2.0 'pandas<3'   # arch fails to import under pandas 3
    /tmp/rlv/bin/python scripts/reference/rliable_improvement.py
"""
import json

import numpy as np
from rliable import library as rly
from rliable import metrics

# agent -> [seed][track] mean race scores (the test's `fixed_scores`).
SCORES = {
    "a": [[812.0, 640.5, 701.2, 455.0, 690.0, 730.1], [520.3, 610.0, 598.8, 700.2, 640.0, 580.5]],
    "b": [[600.0, 640.5, 580.2, 710.9, 505.5, 650.0], [610.0, 415.2, 560.0, 590.1, 600.0, 633.3]],
    "c": [[580.0, 450.5, 660.2, 590.0, 545.5, 610.0], [630.0, 575.0, 540.0, 588.8, 620.0, 464.4]],
}


def main() -> None:
    arrays = {k: np.array(v, dtype=float).T for k, v in SCORES.items()}
    pairs = {f"{x},{y}": (arrays[x], arrays[y]) for x, y in [("a", "b"), ("a", "c"), ("b", "c")]}
    points, cis = rly.get_interval_estimates(
        pairs, metrics.probability_of_improvement, reps=50000
    )
    out = {k: {"point": float(points[k]), "ci": [float(cis[k][0][0]), float(cis[k][1][0])]}
           for k in pairs}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
