#!/usr/bin/env python3
"""Functions longer than a limit (default 120 lines) in the workspace's crates, tests left out.

A function runs from its `fn` line to the line of its closing brace; braces inside comments, strings
and character literals are not counted. Code under `#[cfg(test)]` and the `tests/` and `benches/`
directories is left out. Prints `LINES path:line name`, longest first, and exits 1 if any is over.

    python3 scripts/long_functions.py [--max N] [REPO]
"""
import pathlib
import re
import sys

CRATES = ["foundation", "env", "baselines", "dlc", "arena", "experiments", "harness", "python"]
FN = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+|async\s+|unsafe\s+|extern\s+\"C\"\s+)*fn\s+([A-Za-z_][A-Za-z0-9_]*)")
TOKEN = re.compile(r'//.*|/\*.*?\*/|b?r#*".*?"#*|b?"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])\'|[{}]')


def braces(line: str) -> int:
    """The net brace count of a line, literals and comments left out."""
    n = 0
    for t in TOKEN.findall(line):
        n += {"{": 1, "}": -1}.get(t, 0)
    return n


def functions(path: pathlib.Path):
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].strip() == "#[cfg(test)]":
            # Skip the item the attribute is on (a `mod tests { … }` or one function).
            depth, j, opened = 0, i + 1, False
            while j < len(lines):
                depth += braces(lines[j])
                opened = opened or "{" in lines[j]
                if opened and depth <= 0:
                    break
                j += 1
            i = j + 1
            continue
        m = FN.match(lines[i])
        if m:
            depth, j, opened = 0, i, False
            while j < len(lines):
                depth += braces(lines[j])
                opened = opened or depth > 0
                if (opened and depth <= 0) or (not opened and lines[j].rstrip().endswith(";")):
                    break
                j += 1
            if opened:
                yield m.group(1), i + 1, j - i + 1
        i += 1


def main() -> int:
    args = sys.argv[1:]
    limit = 120
    if args[:1] == ["--max"]:
        limit, args = int(args[1]), args[2:]
    root = pathlib.Path(args[0] if args else ".")
    found = []
    for crate in CRATES:
        for f in sorted((root / crate / "src").rglob("*.rs")):
            for name, line, n in functions(f):
                found.append((n, f"{f.relative_to(root)}:{line}", name))
    over = sorted((x for x in found if x[0] > limit), reverse=True)
    for n, where, name in over:
        print(f"{n:5} {where} {name}")
    print(f"{len(over)} function(s) over {limit} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
