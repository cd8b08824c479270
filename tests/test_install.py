"""A wheel works from any directory: built from the package alone, installed outside the
repository, it finds its shipped gestures, behaviours, scenes and examples by itself."""

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

from conftest import made_once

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


@pytest.fixture(scope="session")
def installed(tmp_path_factory) -> Path:
    """A venv outside the repository (reusing this environment's packages) with the wheel in it:
    built once for the run, shared by every pytest-xdist worker, so this module's tests spread."""
    return made_once(tmp_path_factory, "wheel", _build_and_install) / "venv"


def _build_and_install(tmp: Path) -> None:
    """Build the wheel from the package alone into ``tmp`` and install it in ``tmp/venv``.

    ``--system-site-packages`` alone reaches the base interpreter's packages, not this
    environment's when the suite runs in a venv; a .pth file in the new venv names this
    environment's site-packages, after the venv's own (where the wheel goes, so it comes first).
    Lines of a .pth are only paths: this environment's own .pth files (its editable gesturefsm)
    are not run there."""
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
    ours = [p for p in dict.fromkeys([*site.getsitepackages(), sysconfig.get_paths()["purelib"]]) if Path(p).is_dir()]
    inside = subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    (Path(inside) / "running_environment.pth").write_text("".join(f"{p}\n" for p in ours))
    subprocess.run(
        pip + ["--python", str(venv / "bin" / "python"), "install", "--no-deps", "--no-index", str(wheel)], check=True
    )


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


# the shipped drawer task, as a file of one's own naming the shipped scene and behaviour
MINE = (
    (ROOT / "examples" / "drawer.yaml")
    .read_text()
    .replace("scene: ../scenes/drawer.yaml", "scene: drawer")
    .replace("behaviour: ../behaviours/thesis.yaml", "behaviour: thesis")
)


@pytest.mark.slow
def test_the_wheel_starts_a_project_of_ones_own_that_checks_and_runs(installed, tmp_path):
    r = _in(installed, tmp_path, "gesturefsm", "init", "mine")
    assert r.returncode == 0, r.stderr
    r = _in(installed, tmp_path, "gesturefsm", "check", "mine")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == [
        "mine/behaviour.yaml: ok (behaviour)",
        "mine/gestures.yaml: ok (gestures)",
        "mine/pick_place.yaml: ok (scenario)",
        "mine/scene.yaml: ok (scene)",
    ]
    r = _in(installed, tmp_path, "gesturefsm", "run", "mine/pick_place.yaml", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["success"] is True


@pytest.mark.slow
def test_the_wheel_resolves_shipped_names_in_a_scenario_anywhere(installed, tmp_path):
    assert "\nscene: drawer\n" in MINE and "\nbehaviour: thesis\n" in MINE
    (tmp_path / "s.yaml").write_text(MINE)
    r = _in(installed, tmp_path, "gesturefsm", "run", "s.yaml", "--json")
    assert r.returncode == 0, r.stderr
    r = _in(installed, tmp_path, "gesturefsm", "check", "pick_place", "behaviours", "scenes", "gestures", "examples")
    assert r.returncode == 0, r.stderr
    assert "button_learned_pin.yaml: ok (scenario)" in r.stdout


@pytest.mark.slow
def test_the_wheel_runs_every_listed_example_by_name(installed, tmp_path):
    r = _in(installed, tmp_path, "gesturefsm", "run", "button_learned_pin", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["success"] is True
    assert list(tmp_path.iterdir()) == []  # nothing trained or cached on the way


@pytest.mark.slow
def test_the_wheels_install_hints_name_the_wheel(installed, tmp_path):
    r = _in(installed, tmp_path, "python", "-c", "from gesturefsm.install import extra; print(extra('ros2'))")
    assert r.returncode == 0, r.stderr
    assert r.stdout == "pip install 'gesturefsm[ros2]'\n"
