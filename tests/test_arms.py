"""Any arm from its URDF: the shipped arms by name, an arm file of one's own, and what a bad one says."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from gesturefsm.errors import ConfigError
from gesturefsm.robot.armfile import load_arm
from gesturefsm.robot.ik import IKSolver

try:
    metadata.distribution("example-robot-data")
    EXTRA = True
except metadata.PackageNotFoundError:
    EXTRA = False
needs_arms_extra = pytest.mark.skipif(not EXTRA, reason="needs the arms extra (example-robot-data)")
ROOT = Path(__file__).resolve().parents[1]
CORE_ARMS = ["iiwa", "panda", "xarm6"]
EXTRA_ARMS = ["ur5", "so101"]


def gesturefsm(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gesturefsm.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


def test_arms_lists_each_shipped_arm_with_its_joints_tool_and_reach():
    r = gesturefsm("arms", "--json")
    assert r.returncode == 0, r.stderr
    arms = {a["name"]: a for a in json.loads(r.stdout)["arms"]}
    assert set(arms) == set(CORE_ARMS + EXTRA_ARMS)
    assert len(arms["iiwa"]["joints"]) == 7 and arms["iiwa"]["tool"] == "suction"
    assert arms["panda"]["tool"] == "gripper" and arms["xarm6"]["source"] == "pybullet_data"
    assert arms["ur5"]["extra"] == "arms" and arms["so101"]["extra"] == "arms"
    if EXTRA:
        assert len(arms["so101"]["joints"]) == 5 and 0.3 < arms["so101"]["reach_m"] < 0.6


def test_the_pandas_fingers_are_found_as_its_gripper():
    panda = load_arm("panda")
    assert [f.joint for f in panda.fingers] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert all(f.open == 0.04 and f.closed == 0.0 for f in panda.fingers)


@pytest.mark.parametrize("name", CORE_ARMS + [pytest.param(n, marks=needs_arms_extra) for n in EXTRA_ARMS])
def test_every_shipped_arm_picks_and_places_the_box(name):
    r = gesturefsm("run", "pick_place", "--arm", name, "--json")
    out = json.loads(r.stdout)
    assert r.returncode == 0, [c for c in out["criteria"] if not c["ok"]]
    assert out["arm"]["name"] == name and out["arm"]["tool"] == load_arm(name).tool


def test_the_dashboard_drives_the_arm_it_is_given():
    from gesturefsm.ui.dashboard import build

    loop, _, problem = build(scenario=str(ROOT / "examples" / "pick_place.yaml"), realtime=False, arm="panda")
    try:
        assert problem is None and loop.engine.arm.model.name == "panda"
        assert len(loop.engine.arm.q()) == 7 and loop.engine.scene.scale < 1.0  # the scene fitted to its reach
    finally:
        loop.engine.close()


@needs_arms_extra
def test_a_five_joint_arm_meets_the_position_and_points_the_tool_as_far_as_it_can():
    ik = IKSolver(load_arm("so101"))
    r = ik.solve(np.array([0.25, 0.0, 0.05]), np.array([1.0, 0, 0, 0]), seed_q=ik.arm.limits.lower * 0)
    assert r.converged and r.pos_err_m < 1e-3
    assert r.rot_err_rad < 0.01  # pointing down: five joints can, their turn about the tool axis left free


def write_arm(tmp_path: Path, urdf: str, arm: str) -> Path:
    (tmp_path / "arm.urdf").write_text(urdf)
    (tmp_path / "arm.yaml").write_text(arm)
    return tmp_path / "arm.yaml"


TWO_LINKS = """<robot name="two">
  <link name="base"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="tip"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.mark.parametrize(
    "urdf, arm, message",
    [
        (
            "<robot><link name='a'>",
            "urdf: arm.urdf\nend_effector: a\ntool: none\n",
            "arm.urdf:1: not valid XML: no element found",
        ),
        (
            TWO_LINKS,
            "urdf: arm.urdf\nend_effector: tpi\ntool: none\n",
            "arm.yaml:2: end_effector: no link 'tpi' in arm.urdf; did you mean 'tip'?",
        ),
        (
            TWO_LINKS,
            "urdf: arm.urdf\nend_effector: tip\ntool: suction\nhome: [2.0]\n",
            "arm.yaml:4: home: joint 'j1' at 2 is outside its limits [-1, 1]",
        ),
        (
            TWO_LINKS,
            "urdf: arm.urdf\nend_effector: tip\ntool: gripper\n",
            "arm.yaml:3: tool: gripper, but no finger joint hangs off the hand",
        ),
        (
            TWO_LINKS.replace(
                '<link name="tip"/>',
                '<link name="tip"><visual><geometry><mesh filename="package://nowhere/tip.stl"/></geometry></visual></link>',
            ),
            "urdf: arm.urdf\nend_effector: tip\ntool: none\n",
            "arm.urdf:3: mesh 'package://nowhere/tip.stl' not found",
        ),
        (
            TWO_LINKS.replace('lower="-1"', 'lower="x"'),
            "urdf: arm.urdf\nend_effector: tip\ntool: none\n",
            "arm.urdf:6: <limit lower> must be a finite number, got 'x'",
        ),
    ],
)
def test_a_bad_arm_file_or_urdf_is_one_line_at_its_place(tmp_path, urdf, arm, message):
    path = write_arm(tmp_path, urdf, arm)
    with pytest.raises(ConfigError) as e:
        load_arm(str(path))
    assert str(e.value).replace(str(tmp_path) + "/", "").startswith(message)
    r = gesturefsm("check", str(path))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_a_misspelt_arm_name_gets_a_suggestion_at_its_flag():
    r = gesturefsm("run", "pick_place", "--arm", "pandaa")
    assert r.returncode == 2
    assert r.stderr.strip().startswith("--arm: unknown arm 'pandaa'; did you mean 'panda'?")
