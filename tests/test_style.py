"""ruff keeps the code tidy: the lint rules of pyproject.toml pass, and the code is as ruff formats it."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TREES = ["gesturefsm", "tests", "bench"]


def _ruff(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ruff", *args, *TREES], cwd=ROOT, capture_output=True, text=True)


def test_ruff_finds_nothing_to_say():
    out = _ruff("check")
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_code_is_as_ruff_formats_it():
    out = _ruff("format", "--check")
    assert out.returncode == 0, "run `ruff format gesturefsm tests bench`:\n" + out.stdout + out.stderr
