"""A wheel works from any directory: built from the package alone, installed outside the
repository, it finds its shipped gestures, behaviours, scenes and examples by itself."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# the dashboard's demo, headless (textual's test driver), as its Pilot tests run it
DASHBOARD_DEMO = textwrap.dedent("""
    import asyncio, json, gesturefsm
    from gesturefsm.ui.dashboard import Dashboard, demo

    async def go():
        loop, source = demo(seconds=1.0, realtime=False)
        app = Dashboard(loop, source, stable=True)
        async with app.run_test(size=(150, 45)) as pilot:
            while not loop.done:
                await pilot.pause(0.1)
            await pilot.pause(0.3)
            print(json.dumps({"package": gesturefsm.__file__, "subtitle": app.sub_title,
                              "state": str(app.query_one("#state").render())}))
        loop.stop()

    asyncio.run(go())
""")


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A venv outside the repository (reusing this environment's packages) with the wheel in it."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"  # the package alone: no repository-root folders to fall back on
    shutil.copytree(ROOT / "gesturefsm", src / "gesturefsm", ignore=shutil.ignore_patterns("__pycache__"))
    for f in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / f, src / f)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(
        pip + ["wheel", "--no-deps", "--no-build-isolation", "--no-index", str(src), "-w", str(tmp)],
        check=True,
        cwd=tmp,
    )
    (wheel,) = tmp.glob("gesturefsm-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], check=True)
    subprocess.run(
        pip + ["--python", str(venv / "bin" / "python"), "install", "--no-deps", "--no-index", str(wheel)], check=True
    )
    return venv


def _in(venv: Path, cwd: Path, *cmd: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # only the installed copy
    return subprocess.run(
        [str(venv / "bin" / cmd[0]), *cmd[1:]], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )


@pytest.mark.slow
def test_the_wheel_runs_the_main_job_by_name_from_another_directory(installed, tmp_path):
    r = _in(installed, tmp_path, "gesturefsm", "run", "pick_place", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["success"] is True
    site = str(installed / "lib")
    assert r.stderr.startswith(f"PASS {site}") and "/gesturefsm/shipped/examples/pick_place.yaml" in r.stderr


@pytest.mark.slow
def test_the_wheel_lists_its_examples_with_a_description_each(installed, tmp_path):
    r = _in(installed, tmp_path, "gesturefsm", "examples", "--json")
    assert r.returncode == 0, r.stderr
    names = {e["name"]: e["description"] for e in json.loads(r.stdout)["examples"]}
    assert names["pick_place"] == "pick box_a and place it in its goal region"
    assert set(names) >= {"button", "drawer", "pick_place"} and all(names.values())


@pytest.mark.slow
def test_the_wheel_starts_the_dashboard_demo_from_another_directory(installed, tmp_path):
    r = _in(installed, tmp_path, "python", "-c", DASHBOARD_DEMO)
    assert r.returncode == 0, r.stderr
    shown = json.loads(r.stdout.splitlines()[-1])
    assert shown["package"].startswith(str(installed))
    assert shown["subtitle"] == "source: synthetic hand (demo operator)"
    assert "interactive" in shown["state"], shown["state"]
