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


# what the block's commands leave in the clone (the README says they make these)
MADE = ("run.jsonl", "pick_place.png", "hand.jsonl")


def tracked() -> set[str]:
    """What a fresh copy holds before any command runs: the clone's tracked files and their folders."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return set()
    names = set(filter(None, listed.decode().split("\0")))
    return names | {str(parent) for name in names for parent in Path(name).parents if str(parent) != "."}


def files_named(cmd: str, clone_files: set[str]) -> set[str]:
    """The paths ``cmd`` mentions that a fresh clone lacks: what one command makes and a later one reads.

    Any word with a dot or a slash, not an option, counts (a number too: a dependency too many
    only costs time); a word under a tracked link (``examples/x.yaml``) is the clone's own."""
    words = re.findall(r"[^\s'\"=]+", cmd.split(" #")[0])
    paths = {w.rstrip("/") for w in words if ("." in w or "/" in w) and not w.startswith("-")}
    return {p for p in paths if p not in clone_files and not any(p.startswith(f"{c}/") for c in clone_files)}


def runs_before(cmds: list[str], clone_files: set[str]) -> list[list[int]]:
    """For each command, the earlier commands it needs, in the block's order: those naming a file it names
    (and, in turn, what they need). Each command then runs in a fresh clone after exactly these, so the
    block's commands spread over workers and each still finds what the ones before it made."""
    named = [files_named(c, clone_files) for c in cmds]
    before: list[list[int]] = []
    for i in range(len(cmds)):
        need = {j for j in range(i) if named[j] & named[i]}
        for j in list(need):
            need.update(before[j])
        before.append(sorted(need))
    return before


README_COMMANDS = commands(usage_block((ROOT / "README.md").read_text()))


def test_every_file_the_usage_block_makes_is_named_by_a_command():
    for made in MADE:
        assert any(made in files_named(c, tracked()) for c in README_COMMANDS), made


def test_a_command_runs_after_the_earlier_ones_making_what_it_reads():
    cmds = [
        "gesturefsm train dynamic --data d --out models/mine",
        "gesturefsm examples",
        "gesturefsm eval --model models/mine --json > report.json  # the model trained above",
        "gesturefsm check examples/pick_place.yaml",
        "python -c 'print(open(\"report.json\").read())'",
    ]
    assert runs_before(cmds, tracked()) == [[], [], [0], [], [0, 2]]


@pytest.mark.slow
@pytest.mark.parametrize("i", range(len(README_COMMANDS)), ids=lambda i: README_COMMANDS[i].split()[1])
def test_every_command_of_the_usage_block_runs_in_order_in_a_fresh_clone(i, tmp_path, data_dir):
    clone, env = runnable_copy(tmp_path, data_dir)
    cmds = commands(usage_block((clone / "README.md").read_text()))
    timings = []
    for k in [*runs_before(cmds, tracked())[i], i]:
        cmd = cmds[k]
        t0 = time.monotonic()
        r = bash(cmd, clone, env, timeout=900)
        timings.append((round(time.monotonic() - t0, 1), cmd.split("#")[0].strip()))
        assert r.returncode == 0, f"{cmd}\nexit {r.returncode}\n{r.stderr[-3000:]}"
        if "--json" in cmd:
            json.loads(r.stdout)  # stdout is the JSON object alone
    print("\n".join(f"{t:6.1f} s  {c}" for t, c in timings))  # where the time goes (pytest -s)
    for made in MADE:
        if made in files_named(cmds[i], tracked()):
            assert (clone / made).is_file(), made
