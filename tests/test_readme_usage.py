"""The README's quickstart runs as written: top to bottom, in a fresh copy of the clone, each
command making the files the later ones use (the tutorials under docs/ are run the same way,
by tests/test_docs_tutorials.py)."""

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def usage_block(readme: str) -> str:
    """The README's quickstart: the first ```bash block under "Quickstart"."""
    after = readme[readme.index("## Quickstart") :]
    return re.findall(r"^```bash\n(.*?)^```", after, re.S | re.M)[0]


def commands(block: str) -> list[str]:
    """The block's commands: continued lines joined, a heredoc kept with its command."""
    out, lines = [], block.splitlines()
    while lines:
        line = lines.pop(0)
        if not line.strip():
            continue
        while line.endswith("\\"):
            line = line[:-1] + lines.pop(0)
        here = re.search(r"<<'(\w+)'", line)
        if here:
            while True:
                more = lines.pop(0)
                line += "\n" + more
                if more == here.group(1):
                    break
        out.append(line)
    return out


def fresh_clone(dest: Path) -> Path:
    """The clone's tracked files (as the working tree has them; links kept as links)."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    for name in filter(None, listed.decode().split("\0")):
        src, dst = ROOT / name, dest / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_symlink():
            dst.symlink_to(os.readlink(src))
        elif src.exists():
            shutil.copy2(src, dst)
    return dest


def runnable_copy(tmp_path: Path, data_dir: Path) -> tuple[Path, dict]:
    """A fresh copy of the clone in ``tmp_path`` with ``../shared`` beside it, and the environment
    in which ``gesturefsm`` and ``python`` are this interpreter running the copy's package."""
    clone = fresh_clone(tmp_path / "clone")
    (tmp_path / "shared").symlink_to(data_dir.parent.resolve())  # ../shared/data, read in place
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "gesturefsm").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m gesturefsm.cli "$@"\n')
    (bin_dir / "gesturefsm").chmod(0o755)
    (bin_dir / "python").symlink_to(sys.executable)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "PYTHONPATH": str(clone)}
    return clone, env


def bash(script: str, cwd: Path, env: dict, timeout: float) -> subprocess.CompletedProcess:
    """Run ``script`` with bash in ``cwd``, stopping at its first failing command, no input."""
    return subprocess.run(
        ["bash", "-euo", "pipefail", "-c", script],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


def test_the_usage_block_is_the_kind_a_reader_can_paste():
    block = usage_block((ROOT / "README.md").read_text())
    assert block.startswith("gesturefsm ") and "..." not in block
    assert "dashboard" not in block  # interactive: a block of its own
    assert len(commands(block)) >= 5


@pytest.mark.slow
def test_every_command_of_the_usage_block_runs_in_order_in_a_fresh_clone(tmp_path, data_dir):
    clone, env = runnable_copy(tmp_path, data_dir)
    timings = []
    for cmd in commands(usage_block((clone / "README.md").read_text())):
        t0 = time.monotonic()
        r = bash(cmd, clone, env, timeout=900)
        timings.append((round(time.monotonic() - t0, 1), cmd.split("#")[0].strip()))
        assert r.returncode == 0, f"{cmd}\nexit {r.returncode}\n{r.stderr[-3000:]}"
        if "--json" in cmd:
            json.loads(r.stdout)  # stdout is the JSON object alone
    print("\n".join(f"{t:6.1f} s  {c}" for t, c in timings))  # where the time goes (pytest -s)
    for made in ("run.jsonl", "pick_place.png", "hand.jsonl"):
        assert (clone / made).is_file(), made
