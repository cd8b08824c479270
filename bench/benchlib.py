"""What every bench shares: a ``--quick`` flag, the machine's speed reference, and one
way to write its figures.

A bench ends with :func:`emit`: it prints one JSON line (the figures, named with their
units) and writes ``bench/results/<name>.json``, which ``python bench/figures.py`` turns
into the docs' figures page. A ``--quick`` run checks that the bench still runs (tiny
sizes, seconds); its figures mean nothing, so it writes no result file unless
``GESTUREFSM_BENCH_RESULTS`` names a folder for it (the suite's smoke test does).

    from benchlib import bench_parser, emit

    ap = bench_parser(__doc__)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    ...
    emit("dtw", {"query_ms_p50": 0.8}, args, goals={"query_ms_p50": "<= 1"})
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
from pathlib import Path

from cpuref import python_ns

BENCH = Path(__file__).resolve().parent
RESULTS = BENCH / "results"


def bench_parser(doc: str | None) -> argparse.ArgumentParser:
    """An argument parser with the bench's first docstring line and ``--quick``."""
    ap = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0] if doc else None)
    ap.add_argument("--quick", action="store_true", help="tiny sizes: checks the bench runs; its figures mean nothing")
    return ap


def require(*modules: str) -> None:
    """Stop the bench with one line naming what to install, and exit code 2, when a module it
    needs is missing: with only some extras installed, a bench says what it lacks (nothing is
    written), where an import would end in a traceback."""
    import importlib.util

    from gesturefsm.install import missing_module

    for module in modules:
        if importlib.util.find_spec(module) is None:
            hint = missing_module(module) or f"this needs {module}"
            print(f"bench/{Path(sys.argv[0]).name}: {hint}", file=sys.stderr)
            raise SystemExit(2)


def machine() -> dict:
    """The kind of machine a figure was made on: cores, processor and Python's loop speed."""
    return {
        "cores": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "python_loop_ns": python_ns(steps=500_000),
    }


def emit(
    name: str,
    figures: dict,
    args: argparse.Namespace | None = None,
    *,
    goals: dict | None = None,
    notes: dict | None = None,
) -> dict:
    """Print the bench's closing JSON line and write its result file.

    ``figures`` are the measurements, each key naming its unit (``query_ms_p50``,
    ``accuracy``). ``goals`` maps a figure's key to its goal or anchor as text
    (``">= 0.93"``, ``"thesis: 0.88"``); ``notes`` maps a key to a short sentence the
    figures page prints beside it (a miss and why).
    """
    quick = bool(getattr(args, "quick", False))
    doc = {
        "bench": name,
        "command": "python " + " ".join(["bench/" + Path(sys.argv[0]).name, *sys.argv[1:]]),
        "date": _dt.date.today().isoformat(),
        "quick": quick,
        "machine": machine(),
        "figures": figures,
        "goals": goals or {},
        "notes": notes or {},
    }
    out_dir = os.environ.get("GESTUREFSM_BENCH_RESULTS")
    target = Path(out_dir) if out_dir else (None if quick else RESULTS)
    if target is not None:
        target.mkdir(parents=True, exist_ok=True)
        (target / f"{name}.json").write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n")
    print(json.dumps(figures), flush=True)
    return doc
