#!/usr/bin/env python3
"""The paper's three claims held against a reproduce run's report (docs/protocol.md#the-long-run).

Reads the run's `stage_summary.csv` (panels A–D: means over seeds with the report's 95 % bootstrap
CIs) and its single-agent evaluations, and decides each claim as reproduced, not reproduced or
undecided at this sample size, printing the numbers that decide it:

1. At the last stage the joint-model methods (`joint`, `dlc`) beat `individual` in 70–80 % of their
   races (panel B). Reproduced if a method's CI lies above 0.5 and meets [0.70, 0.80]; not
   reproduced if its CI lies below 0.5, or wholly outside [0.70, 0.80] on either side; undecided
   otherwise.
2. `individual` is ahead early in training (panel B at the first two stages after 0). Reproduced at
   a stage if both methods' CIs lie below 0.5; not reproduced if either lies above 0.5; undecided
   otherwise.
3. `individual` is ahead alone on the track (single-agent scores, panel D). At each stage, the
   difference of seed means (individual − M) with a paired bootstrap over seeds (10,000
   replicates, percentile 95 % CI, Python's `random` seeded 0: an independent computation, not the
   report's). Reproduced at a stage if the CI lies above 0 for both methods; not reproduced if
   either lies below 0; undecided otherwise.

With --improvement, the probability of improvement of each joint-model method over `individual`
from an `improvement.csv` (`harness compare --run DIR --stage N --no-references`).

    python3 scripts/long/claims.py [--run results/reference/long] [--improvement FILE] [--json]
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import random
import sys

JOINT = ("joint", "dlc")


def read(path: pathlib.Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def panel(rows: list[dict], name: str) -> dict[tuple[str, int], dict]:
    return {(r["method"], int(r["stage"])): r for r in rows if r["panel"] == name}


def estimate(r: dict) -> dict:
    return {"mean": float(r["mean"]), "lo": float(r["mean_ci_low"]), "hi": float(r["mean_ci_high"]),
            "seeds": int(r["seeds"])}


def decide_share(e: dict) -> str:
    """Claim 1 for one method: its win ratio against `individual` lies in 70–80 %."""
    if e["hi"] < 0.70 or e["lo"] > 0.80:
        return "not reproduced"
    return "reproduced" if e["lo"] > 0.5 else "undecided"


def beyond(per: dict[str, dict], threshold: float, above: bool) -> str:
    """Reproduced if every CI lies beyond `threshold` on the claimed side (above or below), not
    reproduced if any lies beyond it on the other side, undecided otherwise."""
    claimed = (lambda e: e["lo"] > threshold) if above else (lambda e: e["hi"] < threshold)
    against = (lambda e: e["hi"] < threshold) if above else (lambda e: e["lo"] > threshold)
    if any(against(e) for e in per.values()):
        return "not reproduced"
    return "reproduced" if all(claimed(e) for e in per.values()) else "undecided"


def combine(outcomes: list[str]) -> str:
    if "not reproduced" in outcomes:
        return "not reproduced"
    return "reproduced" if all(o == "reproduced" for o in outcomes) else "undecided"


def single_means(run: pathlib.Path, method: str, stage: int) -> dict[str, float]:
    """Each seed's mean single-agent score of `method` at `stage`."""
    out = {}
    for d in sorted((run / "single" / method).glob("s*")):
        f = d / f"stage-{stage:05d}" / "eval_summary.csv"
        if f.is_file():
            out[d.name] = float(read(f)[0]["mean"])
    return out


def paired_difference(a: dict[str, float], b: dict[str, float], reps: int = 10_000) -> dict:
    seeds = sorted(set(a) & set(b))
    diffs = [a[k] - b[k] for k in seeds]
    rng = random.Random(0)
    boot = sorted(sum(rng.choice(diffs) for _ in diffs) / len(diffs) for _ in range(reps))
    return {"mean": sum(diffs) / len(diffs), "lo": boot[int(0.025 * reps)], "hi": boot[int(0.975 * reps) - 1],
            "seeds": len(seeds)}


def claims(run: pathlib.Path, improvement: pathlib.Path | None) -> dict:
    rows = read(run / "stage_summary.csv")
    b = panel(rows, "B")
    stages = sorted({s for (_, s) in b})
    last, early = stages[-1], [s for s in stages if s > 0][:2]
    out: dict = {"run": str(run), "last_stage": last, "early_stages": early}
    c1 = {m: estimate(b[(m, last)]) for m in JOINT if (m, last) in b}
    for e in c1.values():
        e["outcome"] = decide_share(e)
    out["1_joint_models_win_70_80_at_the_end"] = {"stage": last, "vs_individual": c1,
                                                  "outcome": combine([e["outcome"] for e in c1.values()])}
    c2 = {}
    for s in early:
        per = {m: estimate(b[(m, s)]) for m in JOINT if (m, s) in b}
        c2[str(s)] = {"vs_individual": per, "outcome": beyond(per, 0.5, above=False)}
    out["2_individual_ahead_early"] = {"stages": c2, "outcome": combine([v["outcome"] for v in c2.values()])}
    c3 = {}
    for s in stages:
        ind = single_means(run, "individual", s)
        per = {m: paired_difference(ind, single_means(run, m, s)) for m in JOINT}
        c3[str(s)] = {"individual_minus": per, "outcome": beyond(per, 0.0, above=True)}
    out["3_individual_ahead_alone"] = {"stages": c3, "at_last_stage": c3[str(last)]["outcome"]}
    if improvement:
        imp = {(r["agent"], r["over"]): r for r in read(improvement)}
        out["probability_of_improvement_over_individual"] = {
            m: {"p": float(imp[(m, "individual")]["probability"]), "lo": float(imp[(m, "individual")]["lo"]),
                "hi": float(imp[(m, "individual")]["hi"])} for m in JOINT if (m, "individual") in imp}
    return out


def markdown(c: dict) -> str:
    def ci(e, d=2):
        return f"{e['mean']:.{d}f} [{e['lo']:.{d}f}, {e['hi']:.{d}f}]"

    lines = [f"Run {c['run']}: last stage {c['last_stage']}, early stages {c['early_stages']}.", "",
             "| claim | stage | joint | dlc | outcome |", "|---|---|---|---|---|"]
    c1 = c["1_joint_models_win_70_80_at_the_end"]
    v = c1["vs_individual"]
    lines.append(f"| 1. win ratio against individual in 70–80 % | {c1['stage']} | "
                 f"{ci(v['joint'])} ({v['joint']['outcome']}) | {ci(v['dlc'])} ({v['dlc']['outcome']}) | "
                 f"{c1['outcome']} |")
    for s, r in c["2_individual_ahead_early"]["stages"].items():
        v = r["vs_individual"]
        lines.append(f"| 2. individual ahead early (win ratio against it below 0.5) | {s} | {ci(v['joint'])} | "
                     f"{ci(v['dlc'])} | {r['outcome']} |")
    for s, r in c["3_individual_ahead_alone"]["stages"].items():
        v = r["individual_minus"]
        lines.append(f"| 3. individual ahead alone (its single-agent score minus M's) | {s} | "
                     f"{ci(v['joint'], 1)} | {ci(v['dlc'], 1)} | {r['outcome']} |")
    if "probability_of_improvement_over_individual" in c:
        p = c["probability_of_improvement_over_individual"]
        lines += ["", "P(M > individual) at the last stage: " + ", ".join(
            f"{m} {e['p']:.2f} [{e['lo']:.2f}, {e['hi']:.2f}]" for m, e in p.items())]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", type=pathlib.Path, default=pathlib.Path("results/reference/long"))
    ap.add_argument("--improvement", type=pathlib.Path)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    if not (a.run / "stage_summary.csv").is_file():
        sys.exit(f"{a.run}: no stage_summary.csv (run `harness report --run {a.run}` first)")
    c = claims(a.run, a.improvement)
    print(json.dumps(c, indent=1) if a.json else markdown(c))
    return 0


if __name__ == "__main__":
    sys.exit(main())
