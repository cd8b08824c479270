"""Every tutorial, and the getting-started page, runs as written: its ```bash blocks, top to bottom, as one shell script in a
fresh copy of the clone (```console blocks are interactive: shown, not run).

Each tutorial also leaves the files it says it makes; a tutorial page added under
docs/tutorials/ is run without a change here.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from test_readme_usage import bash, runnable_copy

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
    "study.md": ["button-study.json", "real-hands.json", "user_15.yaml"],
}


def bash_blocks(page: str) -> list[str]:
    """The page's ```bash blocks, in order."""
    return re.findall(r"^```bash\n(.*?)^```", page, re.S | re.M)


def script(page: str) -> str:
    """The blocks as one script: it stops at the first failing command, echoing each, and ends
    whatever it left running in the background."""
    head = "set -x\ntrap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n"
    return head + "\n".join(bash_blocks(page))


@pytest.mark.parametrize("page", TUTORIALS, ids=lambda p: p.name)
def test_every_tutorial_has_commands_to_run(page):
    blocks = bash_blocks(page.read_text())
    assert blocks, f"{page.name}: no ```bash block to run"
    assert all("..." not in b for b in blocks), f"{page.name}: a block a reader cannot paste as it is"


@pytest.mark.slow
@pytest.mark.parametrize("page", TUTORIALS, ids=lambda p: p.name)
def test_every_tutorial_runs_top_to_bottom_in_a_fresh_clone(page, tmp_path, data_dir):
    clone, env = runnable_copy(tmp_path, data_dir)
    r = bash(script(page.read_text()), clone, env, timeout=1500)
    assert r.returncode == 0, f"{page.name}: exit {r.returncode}\n{r.stderr[-4000:]}"
    for made in MADE.get(page.name, []):
        assert (clone / made).is_file(), f"{page.name}: {made} was not made"
