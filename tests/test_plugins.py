"""Plugins by entry point: every extensible kind is named in an entry-point group (gesturefsm's own
in its pyproject.toml), a plugin installed beside gesturefsm adds to them without touching it, and
a plugin that fails or claims a taken name is one line while everything else works."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from plugin_dists import write_plugin

ROOT = Path(__file__).resolve().parents[1]


def gesturefsm(*args: str, site: Path | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """The CLI in a process of its own, with ``site`` (a folder of installed plugins) on its path."""
    env = dict(os.environ)
    path = [str(site)] if site else []
    env["PYTHONPATH"] = os.pathsep.join([*path, str(ROOT), env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-m", "gesturefsm.cli", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


def test_every_kind_is_an_entry_point_and_listing_them_imports_none():
    r = gesturefsm("plugins", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["plugins"]
    by = {(p["group"], p["name"]): p for p in rows}
    assert by[("gesturefsm.backends", "sim")] == {
        "group": "gesturefsm.backends",
        "name": "sim",
        "from": "gesturefsm",
        "ref": "gesturefsm.robot.sim:BACKEND",
        "error": None,
    }
    groups = {p["group"] for p in rows}
    assert groups == {
        "gesturefsm.sources",
        "gesturefsm.backends",
        "gesturefsm.observers",
        "gesturefsm.recognizers",
        "gesturefsm.conditions",
        "gesturefsm.arms",
    }
    assert all(p["error"] is None or p["error"].startswith("needs ") for p in rows)  # an extra missing at most


def test_every_saved_dynamic_format_is_a_recognizer_kind():
    from gesturefsm.recognize.dynamic import formats
    from gesturefsm.recognize.kinds import RECOGNIZERS

    assert set(formats.KINDS) <= set(RECOGNIZERS)


@pytest.fixture(scope="module")
def example_site(tmp_path_factory) -> Path:
    """The example plugin, installed by pip into a folder of its own (no index, no build isolation)."""
    if shutil.which("pip") is None and subprocess.run([sys.executable, "-m", "pip", "--version"]).returncode:
        pytest.skip("pip is not installed")
    site = tmp_path_factory.mktemp("site")
    build = tmp_path_factory.mktemp("build") / "example"
    shutil.copytree(ROOT / "plugins" / "example", build)  # pip builds in the source folder: a copy
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-index",
            "--no-build-isolation",
            "--target",
            str(site),
            str(build),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if r.returncode and "setuptools" in r.stderr:
        pytest.skip(f"the example plugin cannot be built here: {r.stderr.strip().splitlines()[-1]}")
    assert r.returncode == 0, r.stderr
    return site


def test_the_example_plugin_installed_beside_gesturefsm_adds_a_source_an_observer_and_an_arm(example_site, tmp_path):
    r = gesturefsm("plugins", "--json", site=example_site)
    assert r.returncode == 0, r.stderr
    theirs = {(p["group"], p["name"]) for p in json.loads(r.stdout)["plugins"] if p["from"] == "gesturefsm-example"}
    assert theirs == {
        ("gesturefsm.sources", "idle"),
        ("gesturefsm.observers", "csv"),
        ("gesturefsm.arms", "panda_suction"),
    }

    # its arm runs the main job, its observer writes the run
    r = gesturefsm(
        "run",
        "pick_place",
        "--arm",
        "panda_suction",
        "--observe",
        "csv:run.csv",
        "--json",
        site=example_site,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert json.loads(r.stdout)["arm"]["name"] == "panda_suction"
    rows = (tmp_path / "run.csv").read_text().splitlines()
    assert rows[0] == "t,state,x,y,z" and len(rows) > 1000
    assert f"wrote run.csv ({len(rows) - 1} ticks)" in r.stderr

    # its source feeds the recognizer: an open hand, held still
    r = gesturefsm("recognize", "--source", "idle", "--json", site=example_site)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["selected"] == {"open_hand": summary["frames"]} and summary["frames"] > 2000

    # a misspelt name of a plugin's gets the same "did you mean" as gesturefsm's own
    r = gesturefsm("run", "pick_place", "--observe", "cvs:run.csv", site=example_site, cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith("--observe: unknown observer 'cvs'; did you mean 'csv'?")


BROKEN = "raise ImportError('this plugin needs libfoo 2')\n"


def test_a_plugin_that_fails_to_import_is_one_line_and_everything_else_works(tmp_path):
    site = write_plugin(
        tmp_path / "site",
        "broken-plugin",
        {"gesturefsm.sources": {"broken": "broken_source:open"}},
        {"broken_source.py": BROKEN},
    )
    r = gesturefsm("plugins", site=site)
    assert r.returncode == 1
    line = (
        "plugins: source 'broken' from broken-plugin (broken_source:open) failed to load: "
        "ImportError: this plugin needs libfoo 2"
    )
    assert r.stderr.strip().splitlines() == [line]
    r = gesturefsm("recognize", "--source", "broken", site=site)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1] == "--source: " + line.removeprefix("plugins: ")
    r = gesturefsm("run", "pick_place", site=site)  # nothing else is touched
    assert r.returncode == 0, r.stderr[-2000:]


def test_a_plugin_claiming_a_taken_name_is_refused_in_one_line_never_a_silent_override(tmp_path):
    site = write_plugin(
        tmp_path / "site",
        "greedy-plugin",
        {"gesturefsm.backends": {"sim": "greedy:BACKEND"}},
        {"greedy.py": "raise AssertionError('never imported: its name was refused')\n"},
    )
    r = gesturefsm("plugins", "--json", site=site)
    assert r.returncode == 1
    assert json.loads(r.stdout)["problems"] == [
        "robot backend 'sim' from greedy-plugin (greedy:BACKEND) refused: gesturefsm has that name already"
    ]
    r = gesturefsm("run", "pick_place", "--json", site=site)  # gesturefsm's sim, as before
    assert r.returncode == 0 and json.loads(r.stdout)["success"]
