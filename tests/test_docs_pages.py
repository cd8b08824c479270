"""The user pages of building one's own: the tutorial runs top to bottom as written, and the
scenario reference holds every field, step kind and criterion the registries know."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from gesturefsm.scenario.criteria import KINDS
from gesturefsm.scenario.operator import STEP_KINDS
from gesturefsm.scenario.spec import FIELDS, load_scenario

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorials" / "your-own.md"
REFERENCE = ROOT / "docs" / "reference" / "scenarios.md"


def blocks(page: Path, lang: str) -> list[str]:
    """The page's fenced blocks of ``lang``, in order."""
    return re.findall(rf"^```{lang}\n(.*?)^```", page.read_text(), re.S | re.M)


@pytest.mark.slow
def test_the_tutorial_runs_top_to_bottom_in_an_empty_folder(tmp_path):
    bin_dir = tmp_path / "bin"  # `gesturefsm` is this interpreter with this package
    bin_dir.mkdir()
    (bin_dir / "gesturefsm").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m gesturefsm.cli "$@"\n')
    (bin_dir / "gesturefsm").chmod(0o755)
    work = tmp_path / "work"
    work.mkdir()
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    script = "\n".join(blocks(TUTORIAL, "bash"))
    assert script.startswith("gesturefsm init mine\n")
    r = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", script], cwd=work, env=env, capture_output=True, text=True, timeout=900
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    passes = [line for line in r.stdout.splitlines() if line.startswith("PASS mine/pick_place.yaml")]
    assert len(passes) == 3  # as copied, as edited, with the shipped scene by name
    assert "  [ok] state(state=paused): the machine is in paused" in r.stdout
    assert "scene: pick_place\n" in (work / "mine" / "pick_place.yaml").read_text()


def test_the_reference_scenario_is_a_valid_file(tmp_path):
    (scenario,) = blocks(REFERENCE, "yaml")
    (tmp_path / "all.yaml").write_text(scenario)
    sc = load_scenario(tmp_path / "all.yaml")
    assert sc.scene.path.endswith("scenes/all_tasks.yaml")


def test_the_reference_shows_and_explains_every_step_kind_and_criterion(tmp_path):
    (scenario,) = blocks(REFERENCE, "yaml")
    (tmp_path / "all.yaml").write_text(scenario)
    sc = load_scenario(tmp_path / "all.yaml")
    used_steps = {next(k for k in STEP_KINDS if k in step) for step in sc.operator["script"]}
    assert used_steps == set(STEP_KINDS)
    assert {c.kind for c in sc.criteria + sc.failures} == set(KINDS)
    headings = re.findall(r"^### (\w+)$", REFERENCE.read_text(), re.M)
    assert sorted(headings) == sorted([*STEP_KINDS, *KINDS])


def test_the_reference_explains_every_top_level_field():
    explained = re.findall(r"^- `(\w+)`:", REFERENCE.read_text(), re.M)
    assert explained == list(FIELDS)
