#!/usr/bin/env python3
"""A results page (index.html of `harness compare` or `harness report`) in a real browser.

Reads the page's embedded replays, and computes on its own, from the first replay's file data, where
each car's nose is on the canvas at step K when the player follows that car (the player's view:
a 640-pixel canvas 60 env units wide centred on the car, y up). Loads the page from file:// in
headless Chromium (Debian's `chromium`; scripts/install_chromium.sh) with `#selftest&step=K&probes=…`,
which makes the player follow each car at step K and write, into the DOM, the canvas pixels at the
car's hull origin and at the probe, and every script error. Then:
- no script error;
- both pixels of each car are the car's colour from the replay file;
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


def nose_probes(data: dict, step: int) -> tuple[list[list[float]], int]:
    """Each car's nose pixel at `step` in the view that follows it, from the replay data alone."""
    r = data["replays"][data["first"]]
    k = min(step, r["frames"] - 1)
    probes = []
    for c in r["cars"]:
        a = sum(c["angle"][: k + 1]) / 1000
        dx = 100 * (math.cos(a) * NOSE[0] - math.sin(a) * NOSE[1])
        dy = 100 * (math.sin(a) * NOSE[0] + math.cos(a) * NOSE[1])
        probes.append([CANVAS / 2 + dx * FOLLOW_SCALE, CANVAS / 2 - dy * FOLLOW_SCALE])
    return probes, k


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
    probes, step = nose_probes(data, args.step)
    probe_arg = ";".join(f"{x:.3f},{y:.3f}" for x, y in probes)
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
        for i, c in enumerate(result["cars"]):
            for what, rgb in (("hull origin", c["origin"]), (f"nose {c['probe']}", c["at_probe"])):
                if rgb != c["color"]:
                    problems.append(
                        f"car {i} ({c['agent']}) at step {result['step']}: the pixel at its {what} is {rgb}, "
                        f"its colour {c['color']}")
        if not result["cars"]:
            problems.append("the first replay has no cars")
    if args.leaderboard:
        problems += leaderboard_problems(dom, args.leaderboard)
    if args.screenshot:
        args.screenshot.parent.mkdir(parents=True, exist_ok=True)
        run_browser([f"--screenshot={args.screenshot.resolve()}", "--window-size=1200,2400", page.as_uri()])
    print(json.dumps({"page": str(args.page), "replay": result.get("replay"), "step": result.get("step"),
                      "cars": len(result.get("cars", [])), "ok": not problems, "problems": problems}))
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
