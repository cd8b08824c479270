"""ruff keeps the code tidy: the lint rules of pyproject.toml pass on the package, tests and benches."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing_to_say():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "gesturefsm", "tests", "bench"],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
