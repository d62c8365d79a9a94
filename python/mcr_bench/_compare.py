"""`compare`: your agents against the committed DLC baselines, as ``harness compare`` runs it."""

from __future__ import annotations

import json
import os
import shutil
import tempfile

from . import _checks
from ._agent import Agent, _adapter
from ._core import compare_json


def compare(agents, baselines="quick", seeds=None, races_per_pairing=20, out=None, *,
            max_steps=1000, references=True, progress=False):
    """Races ``agents`` against the committed baselines (``dlc``, ``individual``, ``joint`` of each
    seed) and the references ``racer`` and ``random``: one round robin per baseline seed, the same
    tournaments, seeds and files as ``harness compare``. Returns the leaderboard, best first, as a
    list of dicts with ``leaderboard.csv``'s columns (numbers in full precision).

    ``agents`` maps labels to spec strings (``"racer"``, ``"pure-pursuit:k=6"``,
    ``"external:python3 my_agent.py"``), ``Agent`` objects (raced by their spec) or callables
    ``f(observation, state) -> action``, raced in-process. Races run on several threads; a callable
    is called from one of them at a time, with its car's (96, 96, 3) uint8 observation and the race
    state, whose ``state["car"]`` is the index of the car it drives (``state["cars"][state["car"]]``
    its own car) and ``state["step"]`` 0 at a race's start. ``seeds``: the baseline seeds (default:
    every seed of the set, ``[0, 1, 2]`` for ``"quick"``, ``[0, …, 4]`` for ``"long"``). ``out``: the directory to write (``DIR/sK/``, ``leaderboard.csv``,
    ``improvement.csv``, ``index.html``; rerunning resumes it, so give a new one when an agent
    changes); by default a temporary one, removed afterwards. ``max_steps``: steps per race (the
    protocol's 1000); ``references=False`` leaves out ``racer`` and ``random``; ``progress=True``
    prints the tournaments' progress on stderr."""
    if not isinstance(agents, dict) or not agents:
        raise ValueError(
            "agents must be a non-empty dict of label -> spec string, Agent or callable, "
            f"e.g. {{'mine': my_policy}}; got {agents!r}")
    entries = []
    for label, a in agents.items():
        if not isinstance(label, str) or not label.strip() or any(c in label for c in "@:,"):
            raise ValueError(f"agent label {label!r} must be a non-empty string without '@', ':' or ','")
        if isinstance(a, str):
            entries.append((label, a))
        elif isinstance(a, Agent):
            entries.append((label, a.spec))
        elif callable(a):
            entries.append((label, _adapter(a, f"agent {label!r}")))
        else:
            raise ValueError(
                f"agents[{label!r}] must be a spec string, an Agent or a callable f(observation, state); got {a!r}")
    if not isinstance(baselines, str):
        raise ValueError(f"baselines must be the name of a committed set such as 'quick', got {baselines!r}")
    if seeds is not None and (isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__")):
        raise ValueError(f"seeds must be a list of baseline seeds such as [0, 1, 2], got {seeds!r}")
    if seeds is not None:
        seeds = [_checks.check_int(k, "seeds[]", 0, 2**32 - 1) for k in seeds]
    races_per_pairing = _checks.check_int(races_per_pairing, "races_per_pairing", 2, 2**32 - 1)
    if races_per_pairing % 2:
        raise ValueError(
            f"races_per_pairing must be even (each track is raced twice, the cars swapped), got {races_per_pairing}")
    max_steps = _checks.check_int(max_steps, "max_steps", 1, 2**32 - 1)
    temporary = out is None
    path = tempfile.mkdtemp(prefix="mcr-compare-") if temporary else os.fspath(out)
    try:
        table = json.loads(compare_json(entries, baselines, seeds, races_per_pairing, max_steps,
                                        path, bool(references), bool(progress)))
    finally:
        if temporary:
            shutil.rmtree(path, ignore_errors=True)
    return [dict(zip(table["header"], row)) for row in table["rows"]]
