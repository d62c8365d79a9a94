#!/usr/bin/env python3
"""A results page (index.html of `harness compare` or `harness report`) in a real browser.

Reads the page's embedded replays, and computes on its own, from the first replay's file data, the
probes at step K: in the view that follows car i (the player's view: a 640-pixel canvas 60 env
units wide centred on the car, y up), a point of car i's nose and the hull origin of every other
car on the canvas. Loads the page from file:// in headless Chromium (Debian's `chromium`;
scripts/install_chromium.sh) with `#selftest&step=K&probes=…`, which makes the player follow each
car at step K and write, into the DOM, the canvas pixels at the car's hull origin and at the
probes, and every error the page saw (script errors, failed loads, unhandled rejections,
console.error). Then:
- no error;
- each probe's pixel is the colour of its car in the replay file (so the poses are decoded right:
  the other cars sit where the file puts them relative to the followed one);
- nothing is loaded from the network, and every file the page names is beside it;
- with --leaderboard, the page's leaderboard rows are leaderboard.csv's, value for value (as rounded
  on the page);
- a screenshot of the page is written to --screenshot.
Prints one JSON line; exits 1 on any failure.

    python3 scripts/page_check.py --page DIR/index.html [--leaderboard DIR/leaderboard.csv] \
        [--step 50] --screenshot OUT.png
"""

from __future__ import annotations

import argparse
import csv
import html.parser
import json
import math
import pathlib
import re
import shutil
import subprocess
import sys


def chromium() -> str:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("no chromium on PATH: run scripts/install_chromium.sh (Debian's chromium package)")


def run_browser(args: list[str]) -> str:
    base = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--virtual-time-budget=5000"]
    r = subprocess.run(base + args, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        sys.exit(f"chromium failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


class Tables(html.parser.HTMLParser):
    """The text of every cell of the table with a given id."""

    def __init__(self, table_id: str):
        super().__init__()
        self.table_id, self.inside, self.rows, self.cell = table_id, False, [], None

    def handle_starttag(self, tag, attrs):
        if tag == "table" and dict(attrs).get("id") == self.table_id:
            self.inside = True
        elif self.inside and tag == "tr":
            self.rows.append([])
        elif self.inside and tag in ("td", "th"):
            self.cell = ""

    def handle_endtag(self, tag):
        if tag == "table":
            self.inside = False
        elif self.inside and tag in ("td", "th") and self.cell is not None:
            self.rows[-1].append(self.cell.strip())
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data


class Selftest(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.on, self.text = False, ""

    def handle_starttag(self, tag, attrs):
        self.on = tag == "pre" and dict(attrs).get("id") == "mcr-selftest"

    def handle_endtag(self, tag):
        self.on = False

    def handle_data(self, data):
        if self.on:
            self.text += data


CANVAS = 640
FOLLOW_SCALE = CANVAS / 6000  # pixels per 1/100 env unit
NOSE = (0.0, 2.3)  # a point inside the hull's nose polygons, in the car's frame (env units)


def embedded_data(page: pathlib.Path) -> dict:
    text = page.read_text()
    start = text.index('<script type="application/json" id="mcr-data">') + len('<script type="application/json" id="mcr-data">')
    end = text.index("</script>", start)
    return json.loads(text[start:end].replace("<\\/", "</"))


def absolute(deltas: list[int], k: int) -> int:
    return sum(deltas[: k + 1])


def probes_of(data: dict, step: int) -> tuple[list[tuple[int, float, float, int]], int]:
    """From the replay data alone, the probes at `step`: in the view that follows car i, a point of
    car i's nose and the hull origin of every other car inside the canvas. Each is
    (view, x, y, the car whose colour it must be)."""
    r = data["replays"][data["first"]]
    k = min(step, r["frames"] - 1)
    pose = [(absolute(c["x"], k), absolute(c["y"], k), absolute(c["angle"], k) / 1000) for c in r["cars"]]
    probes = []
    for i, (xi, yi, a) in enumerate(pose):
        dx = 100 * (math.cos(a) * NOSE[0] - math.sin(a) * NOSE[1])
        dy = 100 * (math.sin(a) * NOSE[0] + math.cos(a) * NOSE[1])
        probes.append((i, CANVAS / 2 + dx * FOLLOW_SCALE, CANVAS / 2 - dy * FOLLOW_SCALE, i))
        for j, (xj, yj, _) in enumerate(pose):
            x, y = CANVAS / 2 + (xj - xi) * FOLLOW_SCALE, CANVAS / 2 - (yj - yi) * FOLLOW_SCALE
            if j != i and 10 <= x < CANVAS - 10 and 10 <= y < CANVAS - 10:
                probes.append((i, x, y, j))
    return probes, k


def resource_problems(page: pathlib.Path) -> list[str]:
    """The page loads nothing from the network, and every file it names beside it exists."""
    text = page.read_text()
    problems = []
    for m in re.finditer(r'(?:src|href)="([^"#]+)"|url\(([^)]+)\)', text):
        ref = (m.group(1) or m.group(2)).strip("'\"")
        if re.match(r"[a-z]+:", ref):
            if not ref.startswith(("data:", "file:")):
                problems.append(f"the page loads {ref} from the network")
        elif not (page.parent / ref).exists():
            problems.append(f"the page names {ref}, which is not beside it")
    return problems


def leaderboard_problems(dom: str, csv_path: pathlib.Path) -> list[str]:
    t = Tables("leaderboard")
    t.feed(dom)
    page = t.rows[1:]
    with open(csv_path, newline="") as f:
        want = list(csv.DictReader(f))
    problems = []
    if len(page) != len(want):
        return [f"the page has {len(page)} leaderboard rows, {csv_path} {len(want)}"]

    def ci(r, k, d):
        return f"{float(r[k]):.{d}f} [{float(r[k + '_lo']):.{d}f}, {float(r[k + '_hi']):.{d}f}]"

    for got, w in zip(page, want):
        expect = [w["rank"], w["agent"], w["seeds"], w["races"], ci(w, "win_ratio", 3),
                  ci(w, "mean_score", 1), ci(w, "elo", 0)]
        if got != expect:
            problems.append(f"leaderboard row {w['rank']}: page {got}, csv {expect}")
    return problems + improvement_problems(dom, csv_path.parent / "improvement.csv",
                                           [w["agent"] for w in want])


def improvement_problems(dom: str, csv_path: pathlib.Path, order: list[str]) -> list[str]:
    """The page's probability-of-improvement matrix holds improvement.csv's pairs, rounded."""
    t = Tables("improvement")
    t.feed(dom)
    with open(csv_path, newline="") as f:
        want = {(r["agent"], r["over"]): r for r in csv.DictReader(f)}
    if len(want) != len(order) * (len(order) - 1):
        return [f"{csv_path} has {len(want)} pairs, not every ordered pair of {len(order)} agents"]
    if [r[0] for r in t.rows[1:]] != order or t.rows[0][1:] != order:
        return [f"the improvement matrix's rows and columns are not the leaderboard's agents {order}"]
    problems = []
    for row in t.rows[1:]:
        for b, cell in zip(order, row[1:]):
            a = row[0]
            w = want.get((a, b))
            expect = "–" if a == b else \
                f"{float(w['probability']):.2f} [{float(w['lo']):.2f}, {float(w['hi']):.2f}]"
            if cell != expect:
                problems.append(f"improvement of {a} over {b}: page {cell}, csv {expect}")
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--page", required=True, type=pathlib.Path)
    ap.add_argument("--leaderboard", type=pathlib.Path)
    ap.add_argument("--step", type=int, default=50)
    ap.add_argument("--screenshot", type=pathlib.Path)
    args = ap.parse_args()
    page = args.page.resolve()
    if not page.is_file():
        sys.exit(f"{page}: no such page")
    data = embedded_data(page)
    if not data.get("first"):
        sys.exit(f"{page}: the page embeds no replay")
    probes, step = probes_of(data, args.step)
    probe_arg = ";".join(f"{v},{x:.3f},{y:.3f}" for v, x, y, _ in probes)
    url = f"{page.as_uri()}#selftest&step={step}&probes={probe_arg}"
    dom = run_browser(["--dump-dom", url])
    st = Selftest()
    st.feed(dom)
    problems = []
    if not st.text:
        problems.append("the page wrote no self-test result (no replay, or its script did not run)")
        result = {}
    else:
        result = json.loads(st.text)
        problems += [f"script error: {e}" for e in result["errors"]]
        cars = result["cars"]
        for i, c in enumerate(cars):
            if c["origin"] != c["color"]:
                problems.append(f"car {i} ({c['agent']}) at step {result['step']}: the pixel at its hull "
                                f"origin is {c['origin']}, its colour {c['color']}")
            mine = [p for p in probes if p[0] == i]
            if len(c["probes"]) != len(mine):
                problems.append(f"view of car {i}: {len(c['probes'])} probes read, {len(mine)} sent")
            for (_, x, y, j), got in zip(mine, c["probes"]):
                what = f"car {i}'s nose" if i == j else f"car {j}'s hull origin"
                if j < len(cars) and got["rgb"] != cars[j]["color"]:
                    problems.append(f"following car {i} at step {result['step']}: the pixel at {what} "
                                    f"({x:.1f}, {y:.1f}) is {got['rgb']}, car {j}'s colour {cars[j]['color']}")
        if not result["cars"]:
            problems.append("the first replay has no cars")
    problems += resource_problems(page)
    if args.leaderboard:
        problems += leaderboard_problems(dom, args.leaderboard)
    if args.screenshot:
        args.screenshot.parent.mkdir(parents=True, exist_ok=True)
        run_browser([f"--screenshot={args.screenshot.resolve()}", "--window-size=1200,2400", page.as_uri()])
    print(json.dumps({"page": str(args.page), "replay": result.get("replay"), "step": result.get("step"),
                      "cars": len(result.get("cars", [])), "probes": len(probes), "ok": not problems,
                      "problems": problems}))
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
