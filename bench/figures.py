"""Write docs/figures.md (and the README's headline table) from the benches' result files.

    python bench/figures.py            # rewrite both from bench/results/*.json
    python bench/figures.py --check    # exit 1 when either is stale

Every bench ends with ``benchlib.emit``, which writes ``bench/results/<name>.json``: the
figures, their goals, the command and the machine's speed reference. This page is made from
those files alone, so re-running a bench and then this script is how a figure changes;
nobody types one in. Quick runs (``--quick``) are never listed.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from benchlib import bench_parser

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
RESULTS = BENCH / "results"
PAGE = ROOT / "docs" / "figures.md"
README = ROOT / "README.md"
START, END = "<!-- headline figures: python bench/figures.py -->", "<!-- end of headline figures -->"

# the README's few headline figures: (bench, figure key, what it is)
HEADLINES = [
    ("scenarios", "pick_place.success_rate", "pick/place, 20 seeded simulated operators: success"),
    ("scenarios", "button.success_rate", "button, 20 seeded simulated operators: success"),
    ("arms", "arms.so101.pick_place_success_rate", "pick/place on LeRobot's SO-101 (5 joints, its URDF): success"),
    ("gestures", "static_accuracy", "static gestures on synthetic people, frames once held"),
    ("gestures", "false_fires_per_min", "false fires in ordinary hand motion, per minute"),
    ("gestures", "mmhgr_tuned_heldout_accuracy", "the rules on 18 real hands, tuned without the people scored"),
    ("release_hold", "louo_kept_rate", "a held grab kept through misread frames, people left out of the choice"),
    ("ik", "warm.p50_ms", "IK, warm-started, p50 ms"),
    ("sim", "realtime_factor", "simulation with the controller and IK, times real time"),
    ("machine", "events_per_s", "state machine, events a second (actions and guards included)"),
]

INTRO = """# Figures

Every figure the benches measure, made by `python bench/figures.py` from the result files
the benches write (`bench/results/<name>.json`). To update a figure, re-run its bench (the
command in its row) and then `python bench/figures.py`; nobody edits this page by hand.

Timings depend on the machine. Each row names the machine's speed reference: the time of one
step of a plain Python loop (`python bench/cpuref.py`), ~30-50 ns on a current desktop core and
several times that on a small shared cloud machine. A figure measured at 200 ns a loop step
reads as one from a machine four to six times slower than a desktop. The goal column is the
project's goal or an anchor (the thesis, a published result); *met* and *missed* are worked
out from the goal where it is a plain bound.
"""


def flatten(figures: dict, prefix: str = "") -> dict:
    """Nested figures as ``{"pick_place.success_rate": 1.0}``; a list (a bench's rows, one a case)
    stays in its result file, the page names how many there are."""
    out = {}
    for k, v in figures.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif isinstance(v, list):
            out[key] = f"{len(v)} rows (bench/results/)"
        else:
            out[key] = v
    return out


def verdict(value, goal: str) -> str:
    """``met`` or ``missed`` for a goal that is a plain bound (``>= 0.95``), else empty."""
    m = re.match(r"^\s*(<=|>=|<|>)\s*([-+0-9.eE]+)\s*(?:\(|$)", goal or "")
    if not m or not isinstance(value, (int, float)) or isinstance(value, bool):
        return ""
    bound = float(m.group(2))
    ok = {"<=": value <= bound, ">=": value >= bound, "<": value < bound, ">": value > bound}[m.group(1)]
    return "met" if ok else "**missed**"


PERCENT = re.compile(r"(accuracy|rate|detection|kept)")


def is_share(key: str) -> bool:
    """True for a figure that is a share of something (an accuracy, a rate), shown in percent."""
    return bool(PERCENT.search(key.rsplit(".", 1)[-1]))


def show(value, key: str = "") -> str:
    """A figure as the page prints it: a share as a percentage."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and is_share(key):
        return f"{value:.1%}"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, int) and not isinstance(value, bool):
        return f"{value:,}"
    return "-" if value is None else str(value)


def show_goal(goal: str, key: str = "") -> str:
    """A goal as the page prints it: a bound on a share in percent (``>= 0.95`` as ``>= 95%``)."""
    m = re.match(r"^\s*(<=|>=|<|>)\s*([-+0-9.eE]+)\s*$", goal or "")
    if m and is_share(key):
        return f"{m.group(1)} {float(m.group(2)):.0%}"
    return cell(goal)


def speed(doc: dict) -> str:
    """The machine of a result: its Python loop step and cores."""
    m = doc.get("machine", {})
    return f"{m.get('python_loop_ns', '?')} ns, {m.get('cores', '?')} cores"


def results(folder: Path = RESULTS) -> list[dict]:
    """Every full (not quick) result file, by bench name."""
    docs = []
    for path in sorted(folder.glob("*.json")):
        doc = json.loads(path.read_text())
        if not doc.get("quick"):
            docs.append(doc)
    return docs


def benches() -> list[str]:
    """Every bench script, as ``bench/NAME.py`` (the shared modules and this script left out)."""
    return [f"bench/{p.name}" for p in sorted(BENCH.glob("*.py")) if p.stem not in ("benchlib", "cpuref", "figures")]


def cell(text: str) -> str:
    """``text`` on one line, safe inside a Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def page(docs: list[dict]) -> str:
    """The figures page."""
    parts = [INTRO]
    for doc in docs:
        goals, notes = doc.get("goals", {}), doc.get("notes", {})
        parts += [
            f"## {doc['bench']}",
            "",
            f"`{doc['command']}`, {doc['date']}, Python {doc['machine'].get('python', '?')} "
            f"on {doc['machine'].get('machine', '?')}.",
            "",
            "| figure | measured | goal or anchor | | command | speed reference |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for key, value in flatten(doc["figures"]).items():
            goal = goals.get(key, "")
            note = notes.get(key, "")
            shown = show(value, key) + (f" ({cell(note)})" if note else "")
            parts.append(
                f"| `{key}` | {shown} | {show_goal(goal, key)} | {verdict(value, goal)} | `{doc['command']}` | {speed(doc)} |"
            )
        parts.append("")
    made = {d["command"].split()[1] for d in docs}
    waiting = [f"`python {b}`" for b in benches() if b not in made]
    if waiting:
        parts += [
            "## Benches with no result yet",
            "",
            "These benches have written no result file yet; their figures appear above once one is run:",
            ", ".join(waiting) + ".",
            "",
        ]
    return "\n".join(parts).rstrip() + "\n"


def headline(docs: list[dict]) -> str:
    """The README's table of headline figures, between its markers."""
    by = {d["bench"]: d for d in docs}
    rows = [START, "| figure | measured | goal | speed reference |", "| --- | --- | --- | --- |"]
    for bench, key, what in HEADLINES:
        if bench not in by:
            continue
        doc = by[bench]
        value = flatten(doc["figures"]).get(key)
        if value is None:
            continue
        goal = doc.get("goals", {}).get(key, "")
        rows.append(
            f"| [{what}](docs/figures.md#{bench}) | {show(value, key)} | {show_goal(goal, key)} | {speed(doc)} |"
        )
    rows.append(END)
    return "\n".join(rows)


def with_headline(readme: str, docs: list[dict]) -> str:
    """The README with its headline table made anew (unchanged when it has no markers)."""
    if START not in readme or END not in readme:
        return readme
    head, rest = readme.split(START, 1)
    _, tail = rest.split(END, 1)
    return head + headline(docs) + tail


def main() -> int:
    """Rewrite the page and the README's table, or with ``--check`` exit 1 when either is stale."""
    ap = bench_parser(__doc__)
    ap.add_argument("--check", action="store_true", help="exit 1 when the page or the README is stale")
    args = ap.parse_args()
    docs = results()
    want = {PAGE: page(docs), README: with_headline(README.read_text(), docs)}
    stale = [p for p, text in want.items() if not p.is_file() or p.read_text() != text]
    if args.check:
        for p in stale:
            print(f"{p.relative_to(ROOT)}: stale; run python bench/figures.py", file=sys.stderr)
        return 1 if stale else 0
    for p in stale:
        p.write_text(want[p])
        print(f"wrote {p.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
