"""The smaller silent errors: each now an error, or gone."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gesturefsm.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_record_with_negative_reps_is_an_error_not_a_silent_success(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:  # refused while the arguments are parsed
        main(["record", "--out", str(tmp_path), "--reps", "-1"])
    assert e.value.code == 2
    assert capsys.readouterr().err.strip() == "gesturefsm record: argument --reps: must be >= 1, got -1"
    assert not any(tmp_path.iterdir())


def test_pybullet_build_banner_never_reaches_stdout_or_stderr():
    # a fresh interpreter: the banner is printed at the first import only
    code = (
        "import sys\nfrom gesturefsm.robot.scene import load_scene\nfrom gesturefsm.robot.sim import Simulation\n"
        "s = Simulation(load_scene('scenes/button.yaml'))\nprint('one line', file=sys.stderr)\nprint('{}')\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0
    assert out.stderr == "one line\n" and out.stdout == "{}\n"
