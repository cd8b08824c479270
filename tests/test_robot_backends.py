"""Robot backends: each opens an arm and a task world; a new one is one module and one line."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gesturefsm.errors import ConfigError, OptionError
from gesturefsm.pipeline import PipelineSpec, build
from gesturefsm.robot import robotspec
from gesturefsm.robot.arm import Arm
from gesturefsm.robot.render import Recorder
from gesturefsm.robot.robot import open_robot
from gesturefsm.robot.robotspec import RobotSpec, parse_robot, robot_from_cli
from gesturefsm.robot.scene import load_scene
from gesturefsm.robot.world import TaskWorld
from gesturefsm.runs.runner import run
from gesturefsm.scenario.spec import load_scenario

SCENE = load_scene("scenes/all_tasks.yaml")


@pytest.mark.parametrize("name", ["sim", "kinematic"])
def test_every_local_backend_opens_an_arm_and_a_task_world(name):
    robot = open_robot(RobotSpec(name), SCENE)
    try:
        assert isinstance(robot.arm, Arm) and isinstance(robot.world, TaskWorld)
        assert robot.backend == name
        q0 = robot.arm.q()
        robot.arm.step(q0 + 0.05)
        assert robot.arm.time == pytest.approx(robot.arm.period)
        assert np.abs(robot.arm.q() - q0).max() > 0.0  # it moved towards the target
        assert robot.world.hold is None and robot.world.clicks("button_1") == 0
    finally:
        robot.close()


def test_the_kinematic_robot_does_the_pick_and_place_and_says_what_it_cannot_check():
    sc = load_scenario("examples/pick_place.yaml")
    result = run(sc, robot=RobotSpec("kinematic"))
    by_name = {o.criterion: o for o in result.criteria}
    assert by_name["box_in_goal(box=box_a)"].ok
    collision = by_name["no_collision"]
    assert not collision.checked
    assert collision.why == "cannot be checked: contact is not observed by this robot backend (no physics)"


def test_a_released_box_drops_to_the_table_in_the_kinematic_world():
    robot = open_robot(RobotSpec("kinematic"), SCENE)
    arm, world = robot.arm, robot.world
    box = SCENE.objects()["box_a"]
    # put the tool on the box's top by IK, then lift it 10 cm with the box held
    r = arm.ik.solve(box.action_point, SCENE.mapping.active.orientation, seed_q=arm.q())
    arm.reset(q=r.q)
    arm.set_tool(True)
    assert world.attach() == "box_a"
    lifted = arm.ik.solve(box.action_point + [0, 0, 0.1], SCENE.mapping.active.orientation, seed_q=r.q)
    for _ in range(200):
        arm.step(lifted.q)
    assert world.box_position("box_a")[2] == pytest.approx(box.position[2] + 0.1, abs=0.005)
    arm.set_tool(False)
    assert world.release() == "box_a"
    assert world.box_position("box_a")[2] == pytest.approx(box.size[2] / 2)


def test_an_unknown_backend_is_refused_with_the_closest_name_at_its_line():
    with pytest.raises(ConfigError) as e:
        parse_robot({"backend": "kinematc"}, "scenes/mine.yaml", 12)
    assert str(e.value) == (
        "scenes/mine.yaml:12: robot.backend: unknown robot backend 'kinematc'; did you mean 'kinematic'? "
        "(known: kinematic, ros2, sim)"
    )
    with pytest.raises(OptionError) as e:
        robot_from_cli("sime")
    assert "unknown robot backend 'sime'; did you mean 'sim'?" in str(e.value)


def test_a_backend_without_options_refuses_some_at_their_line():
    with pytest.raises(ConfigError) as e:
        parse_robot({"backend": "kinematic", "speed": 3}, "scenes/mine.yaml", 7)
    assert str(e.value) == "scenes/mine.yaml:7: robot: the kinematic backend takes no options, got speed"


def test_a_video_needs_a_backend_that_can_draw_its_scene():
    robot = open_robot(RobotSpec("kinematic"), SCENE)
    try:
        assert robot.picture is None and robot.renderer is None
        with pytest.raises(OptionError, match="pictures need the simulated robot"):
            Recorder(robot)
    finally:
        robot.close()


def test_a_new_backend_is_one_module_and_its_entry_point(tmp_path, monkeypatch):
    from plugin_dists import write_plugin

    # a backend of its own: the kinematic arm and world under another name, in a module of its own
    source = textwrap.dedent(
        """
        from gesturefsm.robot.kinematic import open_kinematic
        from gesturefsm.robot.robotspec import Backend

        BACKEND = Backend(lambda spec: None, lambda spec, scene, gui: open_kinematic(scene))
        """
    )
    site = write_plugin(
        tmp_path / "site",
        "my-backend",
        {"gesturefsm.backends": {"mine": "my_backend:BACKEND"}},
        {"my_backend.py": source},
    )
    monkeypatch.syspath_prepend(str(site))
    robotspec.ROBOTS.reload()  # as a new process would find it installed
    try:
        pipe = build(PipelineSpec(scene="scenes/all_tasks.yaml", robot=parse_robot({"backend": "mine"}, "s.yaml", 1)))
        try:
            pipe.engine.step(0.01, [])
            assert isinstance(pipe.engine.arm, Arm)
        finally:
            pipe.close()
    finally:
        monkeypatch.undo()
        robotspec.ROBOTS.reload()


def test_listing_the_backends_needs_neither_pybullet_nor_zenoh_running():
    # a spec is read before anything is opened: a scene file names its robot
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from gesturefsm.robot.robotspec import robots; print(' '.join(robots()));"
            "print('pybullet' in sys.modules, 'zenoh' in sys.modules)",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    names, imported = out.stdout.split("\n")[:2]
    assert {"sim", "kinematic", "ros2"} <= set(names.split())  # gesturefsm's own, and a plugin's beside them
    assert imported == "False False"


def test_a_robot_in_code_is_a_robot_or_one_object_that_is_both():
    from gesturefsm.robot.robot import as_robot

    with pytest.raises(TypeError, match="a robot is a Robot, or one object that is both an Arm and a TaskWorld"):
        as_robot(object())
