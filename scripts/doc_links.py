#!/usr/bin/env python3
"""Every `docs/NAME.md` and `docs/NAME.md#anchor` the repository cites exists.

Code comments, scripts and documents cite the project's docs by path and heading anchor; a renamed
heading or a removed file leaves the citation pointing nowhere. Anchors are GitHub's: the heading
lower-cased, punctuation other than `-` and `_` dropped, spaces as `-`, a repeated heading's
anchor suffixed `-1`, `-2`, …. Docs' file names are lower case, so an upper-case placeholder
(`docs/NAME.md`) is not a citation. Prints each broken citation as `FILE:LINE: docs/X.md#a` and exits 1
if there is one.

    python3 scripts/doc_links.py [REPO]
"""
import pathlib
import re
import subprocess
import sys

# `docs/X.md` is the repository's docs; `CRATE/docs/X.md` a crate's own (dlc/docs/).
CITE = re.compile(r"(?:\b([a-z_]+)/)?docs/([a-z0-9_-]+\.md)(#[A-Za-z0-9_-]+)?")


def anchors(doc: pathlib.Path) -> set[str]:
    """The heading anchors of a markdown file (headings inside ``` fences are not headings)."""
    found, seen, fenced = set(), {}, False
    for line in doc.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        m = None if fenced else re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        found.add(slug if n == 0 else f"{slug}-{n}")
    return found


def main() -> int:
    repo = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    files = subprocess.run(["git", "-C", str(repo), "ls-files"], capture_output=True, text=True,
                           check=True).stdout.split()
    docs = {(None, p.name): anchors(p) for p in (repo / "docs").glob("*.md")}
    docs.update({(p.parent.parent.name, p.name): anchors(p) for p in repo.glob("*/docs/*.md")})
    broken = 0
    for name in files:
        if name.startswith("vendor/") or not name.endswith(
                (".rs", ".py", ".sh", ".md", ".toml", ".js", ".html", ".css")):
            continue
        path = repo / name
        if not path.is_file():
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for m in CITE.finditer(line):
                crate, anchor = m.group(1), m.group(3)
                doc = (crate, m.group(2))
                if doc not in docs or (anchor and anchor[1:].lower() not in docs[doc]):
                    print(f"{name}:{i}: {m.group(0)}")
                    broken += 1
    print(f"{broken} broken docs citation(s)")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
