"""Long fuzzing of every loader and of the controller's limits (CI runs the same tests with 25 and 12 examples).

    python bench/fuzz.py [--examples N] [--seed S] [--quick]

Runs tests/test_reliability_fuzz.py (YAML files and bytes, leapjs JSON, npz, model
cards, scripts) and the controller property test of tests/test_reliability_limits.py
with N examples each (default 500), randomised (not CI's fixed sequence). A failure
prints hypothesis's smallest falsifying example. The last line is JSON.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

from benchlib import bench_parser, emit

ROOT = Path(__file__).resolve().parents[1]
TESTS = [
    "tests/test_reliability_fuzz.py",
    "tests/test_reliability_limits.py::test_random_goals_in_random_workspaces_keep_tool_speed_and_box_every_tick",
]


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--examples", type=int, default=500, help="hypothesis examples per test")
    ap.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: random)")
    args = ap.parse_args()
    if args.quick:
        args.examples = 3
    env = {
        **os.environ,
        "GESTUREFSM_FUZZ_EXAMPLES": str(args.examples),
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *TESTS]
    if args.seed is not None:
        cmd.append(f"--hypothesis-seed={args.seed}")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    sys.stderr.write(proc.stdout[-4000:])
    summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    passed = int(m.group(1)) if (m := re.search(r"(\d+) passed", summary)) else 0
    failed = int(m.group(1)) if (m := re.search(r"(\d+) failed", summary)) else 0
    figures = {
        "examples_per_test": args.examples,
        "tests_passed": passed,
        "tests_failed": failed,
        "seconds": round(seconds, 1),
    }
    emit("fuzz", figures, args, goals={"tests_failed": "0"})
    return 0 if proc.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
