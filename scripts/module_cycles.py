#!/usr/bin/env python3
"""Module cycles inside each crate of the workspace (ARCHITECTURE.md: data flows one way).

A module depends on another when its code (comments left out) names `crate::OTHER`, alone or in a
`use crate::{OTHER, …}` group; modules are the top-level ones of each crate's `src/` (a directory
module counts as one). Prints every cycle, shortest
first, as `crate: a -> b -> a`, and exits 1 if there is one.

    python3 scripts/module_cycles.py [REPO]
"""
import pathlib
import re
import sys

CRATES = ["foundation", "env", "baselines", "dlc", "arena", "experiments", "harness", "python"]


def named(code: str) -> set[str]:
    """The top-level modules `code` names after `crate::`, including each item of a `{…}` group."""
    found = set(re.findall(r"crate::([a-z_][a-z0-9_]*)", code))
    for m in re.finditer(r"crate::\{", code):
        depth, item, i = 1, "", m.end()
        while depth and i < len(code):
            ch = code[i]
            depth += {"{": 1, "}": -1}.get(ch, 0)
            if depth == 1 and ch == ",":
                item = ""
            elif depth == 1 and not item and re.match(r"[a-z_]", ch):
                item = re.match(r"[a-z_][a-z0-9_]*", code[i:]).group(0)
                found.add(item)
            i += 1
    return found - {"self"}


def graph(src: pathlib.Path) -> dict[str, set[str]]:
    deps: dict[str, set[str]] = {}
    for f in sorted(src.rglob("*.rs")):
        parts = list(f.relative_to(src).with_suffix("").parts)
        if parts[-1] in ("mod", "lib", "main"):
            parts = parts[:-1]
        module = parts[0] if parts else ""
        code = "\n".join(line.split("//")[0] for line in f.read_text().splitlines())
        deps.setdefault(module, set()).update(named(code))
    return {m: {d for d in ds if d in deps and d != m and d} for m, ds in deps.items() if m}


def cycles(g: dict[str, set[str]]) -> list[tuple[str, ...]]:
    found: set[tuple[str, ...]] = set()

    def walk(start: str, node: str, path: list[str]) -> None:
        for n in sorted(g.get(node, ())):
            if n == start:
                k = path.index(min(path))
                found.add(tuple(path[k:] + path[:k]))
            elif n not in path and n > start:
                walk(start, n, path + [n])

    for m in sorted(g):
        walk(m, m, [m])
    return sorted(found, key=lambda c: (len(c), c))


def main() -> int:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    bad = 0
    for crate in CRATES:
        for c in cycles(graph(root / crate / "src")):
            print(f"{crate}: {' -> '.join(c + (c[0],))}")
            bad += 1
    print(f"{bad} module cycle(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
