"""Every bench still runs: each ``bench/*.py`` with ``--quick`` (tiny sizes, seconds), so an
import error or a changed API fails here rather than on the day somebody measures.

A quick run's figures mean nothing; what is checked is the bench's contract: exit 0, a
closing JSON line of figures, and the result file ``bench/figures.py`` reads.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOT_BENCHES = {"benchlib.py", "cpuref.py", "figures.py"}  # shared helpers and the page generator
BENCHES = sorted(p.name for p in (ROOT / "bench").glob("*.py") if p.name not in NOT_BENCHES)


def test_every_bench_takes_quick_and_writes_through_benchlib():
    lacking = [
        name
        for name in BENCHES
        if "bench_parser" not in (src := (ROOT / "bench" / name).read_text()) or "emit(" not in src
    ]
    assert not lacking, f"benches not on bench/benchlib.py (no --quick or no emit): {lacking}"


def test_a_bench_whose_extra_is_missing_says_what_to_install_in_one_line(tmp_path):
    bench = tmp_path / "needs_rerun.py"
    bench.write_text(
        "import sys\nsys.path.insert(0, sys.argv[1])\nsys.modules['rerun'] = None\n"
        "import importlib.util\nimportlib.util.find_spec = lambda name, *a: None\n"
        "from benchlib import require\nrequire('rerun')\nprint('measured')\n"
    )
    proc = subprocess.run(
        [sys.executable, str(bench), str(ROOT / "bench")], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == ["bench/needs_rerun.py: this needs rerun: pip install -e '.[viz]'"]


@pytest.mark.slow
@pytest.mark.parametrize("name", BENCHES)
def test_bench_runs_quick(name, tmp_path):
    env = {**os.environ, "GESTUREFSM_BENCH_RESULTS": str(tmp_path), "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(
        [sys.executable, f"bench/{name}", "--quick"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    lacking = re.search(rf"^bench/{re.escape(name)}: this needs (\w+): (.*)$", proc.stderr, re.M)
    if proc.returncode == 2 and lacking and importlib.util.find_spec(lacking[1]) is None:
        pytest.skip(f"bench/{name} needs {lacking[1]}: {lacking[2]}")  # its extra is not installed here
    assert proc.returncode == 0, f"bench/{name} --quick exited {proc.returncode}:\n{proc.stderr[-3000:]}"
    last = proc.stdout.strip().splitlines()[-1]
    assert isinstance(json.loads(last), dict), f"bench/{name}: its last line is not a JSON object: {last[:200]}"
    written = list(tmp_path.glob("*.json"))
    assert len(written) == 1, f"bench/{name} wrote {[p.name for p in written]}, not one result file"
    doc = json.loads(written[0].read_text())
    assert doc["quick"] is True and doc["command"].startswith(f"python bench/{name}")
    assert doc["machine"]["python_loop_ns"] > 0
    assert doc["figures"] == json.loads(last)
