"""The project's text says what the software does: a line that numbers the work that made
it, or names an unnamed computer where a kind of machine and its speed reference belong,
fails this test, which names every such file:line (the words it looks for are in HISTORY)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLACES = ["README.md", "docs", "tests", "bench", "gesturefsm"]
SUFFIXES = {".md", ".py", ".yaml", ".yml", ".txt", ".toml", ".json"}
# "Session" in capitals only: a Zenoh session or a pytest fixture's scope is the code's own word
HISTORY = re.compile(
    r"(?i:\bsessions? \d+|\bissues? \d+|\blast session\b|\bthis machine\b|\bthe maintainers run\b|\(issue)"
    r"|\bSession"
)
# the test's own text names the words it looks for
SELF = Path(__file__).resolve()


def offending_lines() -> list[str]:
    """``file:line: text`` for each line that speaks of the project's history."""
    files = []
    for place in PLACES:
        p = ROOT / place
        files += [p] if p.is_file() else sorted(f for f in p.rglob("*") if f.is_file() and f.suffix in SUFFIXES)
    out = []
    for f in files:
        if f.resolve() == SELF or "__snapshots__" in f.parts or "results" in f.parts and f.suffix == ".json":
            continue
        try:
            text = f.read_text()
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if HISTORY.search(line):
                out.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()[:120]}")
    return out


def test_no_history_mentions():
    found = offending_lines()
    assert not found, f"{len(found)} lines speak of the project's history:\n" + "\n".join(found)
