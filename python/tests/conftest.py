"""Shared fixtures: the repository root and the harness binary (the Rust side of the equality tests)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _harness() -> Path | None:
    env = os.environ.get("MCR_HARNESS")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for p in (target / "debug" / "harness", target / "release" / "harness"):
        if p.exists():
            return p
    found = shutil.which("harness")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def harness():
    """A callable running the harness binary, returning its stdout. Without a binary the tests that
    need it are skipped, unless MCR_REQUIRE_HARNESS=1 (CI), where that is a failure."""
    exe = _harness()
    if exe is None or not exe.exists():
        msg = "no harness binary (build it with `cargo build -p harness`, or set MCR_HARNESS)"
        if os.environ.get("MCR_REQUIRE_HARNESS") == "1":
            pytest.fail(msg)
        pytest.skip(msg)

    def run(*args: str) -> str:
        r = subprocess.run([str(exe), *args], capture_output=True, text=True, check=False)
        if r.returncode != 0:
            raise AssertionError(f"harness {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
        return r.stdout

    return run


@pytest.fixture(scope="session")
def golden_dir() -> Path:
    return Path(os.environ.get("MCR_REFERENCE", REPO / "env" / "tests" / "golden"))
