"""Every tutorial, and the getting-started page, runs as written: its ```bash blocks, top to bottom, as shell
scripts in fresh copies of the clone (```console blocks are interactive: shown, not run).

A page's blocks fall into parts that share nothing: no file one block makes and another names,
no job or shell variable one leaves to the next. Each part runs as one script, its blocks in the
page's order, in a fresh copy of its own, so the parts of a long page spread over the suite's
workers while every block still finds what the ones before it made. Each tutorial also leaves
the files it says it makes; a tutorial page added under docs/tutorials/ is run without a change here.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from test_readme_usage import bash, files_named, runnable_copy, tracked

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = [ROOT / "docs" / "getting-started.md", *sorted((ROOT / "docs" / "tutorials").glob("*.md"))]

# what each tutorial's commands leave behind (the pages say they make these)
MADE = {
    "getting-started.md": ["pick_place.png", "run.jsonl", "drawer.json", "thesis.md", "ik.json"],
    "webcam.md": ["hand.jsonl", "hand-summary.json", "my_camera.yaml", "camera-run.png"],
    "gestures.md": [
        "data/me/grab-1.npz",
        "data/me/wave-1.npz",
        "wave.jsonl",
        "five.csv",
        "gp/card.json",
        "dyn/card.json",
        "models/dynamic_synthetic/card.json",
    ],
    "ros2.md": ["my_arm.yaml", "ros2-run.json"],
    "your-arm.md": ["my_arm/my_arm.yaml", "my_arm-run.json", "my_arm.rrd"],
    "study.md": ["button-study.json", "real-hands.json", "user_15.yaml"],
}


# what each extra brings, as an importable module or an installed distribution
EXTRA_PROBES = {
    "ros2": ("zenoh", "rosbags"),
    "webcam": ("mediapipe",),
    "viz": ("rerun",),
    "cluster": ("ray",),
    "arms": ("dist:example-robot-data",),
}


def extras_needed(page: str) -> list[str]:
    """The extras a page says its commands need: those of its prose's ``pip install -e '.[X]'``
    (a page's install line, outside its code blocks, is where it says so)."""
    prose = re.sub(r"^```.*?^```", "", page, flags=re.S | re.M)
    found = re.findall(r"`pip install -e '\.\[([\w,-]+)\]'", prose)
    return sorted({x for group in found for x in group.split(",")})


def missing_extras(page: str) -> list[str]:
    """The extras a page needs that this environment lacks."""
    import importlib.util
    from importlib import metadata

    def present(probe: str) -> bool:
        if probe.startswith("dist:"):
            try:
                metadata.distribution(probe[5:])
                return True
            except metadata.PackageNotFoundError:
                return False
        return importlib.util.find_spec(probe) is not None

    return [x for x in extras_needed(page) if not all(present(p) for p in EXTRA_PROBES.get(x, ()))]


def bash_blocks(page: str) -> list[str]:
    """The page's ```bash blocks, in order."""
    return re.findall(r"^```bash\n(.*?)^```", page, re.S | re.M)


def script(blocks: list[str]) -> str:
    """The blocks as one script: it stops at the first failing command, echoing each, and ends
    whatever it left running in the background."""
    head = "set -x\ntrap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n"
    return head + "\n".join(blocks)


def names(block: str, clone_files: set[str]) -> set[str]:
    """The paths ``block`` names that a fresh clone lacks (what it makes, or reads of what an
    earlier block made), line by line; the shared data beside the clone (``../shared``) is only read."""
    named = set().union(*(files_named(line, clone_files) for line in block.splitlines()))
    return {p for p in named if not p.startswith("../")}


def words(block: str) -> set[str]:
    """The block's words that are not options: a folder made by name (``gesturefsm init mine``)
    is a word, not a path, until a later block names a file in it."""
    return {w for line in block.splitlines() for w in re.findall(r"[^\s'\"=]+", line.split(" #")[0]) if w[0] != "-"}


def overlap(a: set[str], b: set[str]) -> bool:
    """Whether two sets of paths meet: one path, or a folder and a path under it."""
    return any(x == y or x.startswith(y + "/") or y.startswith(x + "/") for x in a for y in b)


def meet(block_a: str, block_b: str, clone_files: set[str]) -> bool:
    """Whether two blocks share a path, or one names a folder (as a bare word) the other names a path in."""
    a, b = names(block_a, clone_files), names(block_b, clone_files)
    folders = lambda paths: {"/".join(p.split("/")[:n]) for p in paths for n in range(1, p.count("/") + 1)}
    return overlap(a, b) or bool(folders(a) & words(block_b)) or bool(folders(b) & words(block_a))


# shell state a block can leave to the next: a change of folder or an exported variable, and
# what a later block reads of it (a job started with & and ended with %1, a variable)
LEAVES_STATE = re.compile(r"(^|[;&|]\s*)(cd|export|pushd)\s|^\s*\w+=", re.M)
USES_STATE = re.compile(r"%\d|\bjobs\b|\bwait\b|\$\{?[A-Za-z_]")


def parts(blocks: list[str], clone_files: set[str]) -> list[list[int]]:
    """The blocks' indices in parts that share nothing, each in the page's order, the parts in
    the order of their first block. Two blocks are in one part when they :func:`meet`, when the
    later one uses a job or variable an earlier one left (it joins the block before it), or when
    the earlier one changes the shell for all that follow (``cd``, ``export``)."""
    part = list(range(len(blocks)))  # union-find: each block's part, by a block of it

    def find(i: int) -> int:
        while part[i] != i:
            i = part[i]
        return i

    def join(i: int, j: int) -> None:
        part[find(j)] = find(i)

    for j, block in enumerate(blocks):
        for i in range(j):
            if meet(blocks[i], block, clone_files) or LEAVES_STATE.search(blocks[i]):
                join(i, j)
        if j and USES_STATE.search(re.sub(r"\$\(jobs -p\)", "", block)):
            join(j - 1, j)
    out: dict[int, list[int]] = {}
    for i in range(len(blocks)):
        out.setdefault(find(i), []).append(i)
    return sorted(out.values())


# pages run top to bottom by a test of their own, where the page says they work: not again here
RUN_ELSEWHERE = {"your-own.md": "tests/test_docs_pages.py runs it in an empty folder"}

CLONE_FILES = tracked()
PARTS = [
    (page, k, ks)
    for page in TUTORIALS
    if page.name not in RUN_ELSEWHERE
    for k, ks in enumerate(parts(bash_blocks(page.read_text()), CLONE_FILES))
]


@pytest.mark.parametrize("page", TUTORIALS, ids=lambda p: p.name)
def test_every_tutorial_has_commands_to_run(page):
    blocks = bash_blocks(page.read_text())
    assert blocks, f"{page.name}: no ```bash block to run"
    assert all("..." not in b for b in blocks), f"{page.name}: a block a reader cannot paste as it is"


def test_blocks_sharing_a_file_a_folder_or_the_shell_run_in_one_part():
    blocks = [
        "gesturefsm init mine\n",  # 0
        "gesturefsm features --names > names.txt\n",  # 1: on its own
        "gesturefsm check mine/pick_place.yaml\n",  # 2: reads what 0 made, in the folder it named
        "gesturefsm sim-robot --seconds 60 > sim.log 2>&1 &\n",  # 3
        "gesturefsm check examples/pick_place.yaml\nkill %1\n",  # 4: ends 3's job
        "python -c 'print(1)'\n",  # 5: on its own
    ]
    assert parts(blocks, tracked()) == [[0, 2], [1], [3, 4], [5]]
    under = ["gesturefsm record --out data/\n", "gesturefsm train dynamic --data data/me\n"]  # a folder, a path in it
    assert parts(under, tracked()) == [[0, 1]]
    assert parts(["cd mine\n", "gesturefsm check .\n", "ls\n"], tracked()) == [[0, 1, 2]]


def test_a_page_says_the_extras_its_commands_need():
    pages = {p.name: extras_needed(p.read_text()) for p in TUTORIALS}
    assert pages["ros2.md"] == ["ros2"] and pages["webcam.md"] == ["webcam"]
    assert pages["your-arm.md"] == ["arms", "viz"] and pages["getting-started.md"] == []
    assert set().union(*map(set, pages.values())) <= set(EXTRA_PROBES)


def test_a_page_run_elsewhere_is_run_there_from_its_first_block():
    for name in RUN_ELSEWHERE:
        test = ROOT / RUN_ELSEWHERE[name].split()[0]
        first = bash_blocks((ROOT / "docs" / "tutorials" / name).read_text())[0]
        assert f'"{name}"' in test.read_text() and first.splitlines()[0] in test.read_text(), name


def test_every_file_a_tutorial_says_it_makes_is_named_by_a_block():
    for page in TUTORIALS:
        named = set().union(*(names(b, CLONE_FILES) for b in bash_blocks(page.read_text())))
        for made in MADE.get(page.name, []):
            assert overlap({made}, named), f"{page.name}: no block names {made}"


@pytest.mark.slow
@pytest.mark.parametrize(
    "page, k, ks", PARTS, ids=[f"{p.name}-{k + 1}of{sum(q == p for q, _, _ in PARTS)}" for p, k, _ in PARTS]
)
def test_every_tutorial_runs_top_to_bottom_in_a_fresh_clone(page, k, ks, tmp_path, data_dir):
    lacking = missing_extras(page.read_text())
    if lacking:
        pytest.skip(f"{page.name} needs the {', '.join(lacking)} extra(s), not installed here")
    clone, env = runnable_copy(tmp_path, data_dir)
    blocks = bash_blocks(page.read_text())
    assert parts(blocks, CLONE_FILES)[k] == ks, f"{page.name}: its parts changed since collection"
    r = bash(script([blocks[i] for i in ks]), clone, env, timeout=1500)
    where = f"{page.name}, blocks {[i + 1 for i in ks]} of {len(blocks)}"
    assert r.returncode == 0, f"{where}: exit {r.returncode}\n{r.stderr[-4000:]}"
    named = set().union(*(names(blocks[i], CLONE_FILES) for i in ks))
    for made in MADE.get(page.name, []):
        if overlap({made}, named):
            assert (clone / made).is_file(), f"{where}: {made} was not made"
