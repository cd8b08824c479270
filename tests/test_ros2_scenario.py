"""Scenarios through the ROS 2 bridge, with ``gesturefsm sim-robot --ros2`` in its own process.

Pick/place passes the criteria it passes with the sim backend; a sim-robot killed
mid-run makes the bridge hold, report the stale state and resume without a jump
when a new one comes up; without object poses and contacts, the criteria that
need them say they cannot be checked.
"""

import threading
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")

from ros2_peers import endpoint, free_port, start_sim_robot  # noqa: E402

from gesturefsm.robot.robotspec import RobotSpec  # noqa: E402
from gesturefsm.robot.ros2.config import parse_config  # noqa: E402
from gesturefsm.robot.ros2.simrobot import SimRobot  # noqa: E402
from gesturefsm.machine.drive import drive  # noqa: E402
from gesturefsm.scenario.criteria import Watch  # noqa: E402
from gesturefsm.pipeline import PipelineSpec, build  # noqa: E402
from gesturefsm.runs.runner import run  # noqa: E402
from gesturefsm.scenario.spec import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PICK_PLACE = ROOT / "examples" / "pick_place.yaml"


def ros2(port: int, **kw) -> RobotSpec:
    return RobotSpec("ros2", {"endpoint": endpoint(port), "connect_timeout_s": 120.0, **kw}, "test")


def test_pick_place_through_the_bridge_passes_the_criteria_it_passes_in_the_sim(tmp_path):
    sc = load_scenario(PICK_PLACE)
    port = free_port()
    proc = start_sim_robot(port, log=tmp_path / "sim-robot.log")
    try:
        bridged = run(sc, robot=ros2(port))
    finally:
        proc.terminate()
        proc.wait(60)
    simulated = run(sc)
    assert simulated.success
    assert [o.as_dict() | {"why": ""} for o in bridged.criteria] == [
        o.as_dict() | {"why": ""} for o in simulated.criteria
    ], [o.as_dict() for o in bridged.criteria]
    assert bridged.success and bridged.stopped == "script done"


def test_a_sim_robot_killed_mid_run_makes_the_bridge_hold_report_stale_and_resume_without_a_jump(tmp_path):
    sc = load_scenario(PICK_PLACE)
    port = free_port()
    proc = start_sim_robot(port, log=tmp_path / "first.log")
    pipe = build(PipelineSpec(scenario=sc, robot=ros2(port)))
    engine, operator, frames_until = pipe.engine, pipe.operator, pipe.frames_until
    robot = engine.arm
    cfg = robot.cfg
    topic = cfg.topic(cfg.command)
    try:
        drive(engine, frames_until, 2.0, operator, realtime=True)  # on its way to the box
        moving = robot.commands_sent
        assert moving > 100
        proc.kill()
        proc.wait(60)
        events = lambda: [e for _, e in engine.safety_events]  # noqa: E731
        # stale, and still stale: on a loaded machine a last late sample may bring it back for a moment
        drive(
            engine,
            frames_until,
            120.0,
            operator,
            stop=lambda tick: "robot_stale" in events() and robot.stale,
            realtime=True,
        )
        assert "robot_stale" in events() and robot.stale
        sent_at_stale, new_at_stale = robot.link.stats()["sent"][topic], robot.commands_sent
        drive(engine, frames_until, 1.0, operator, realtime=True)
        hold_ticks = round(cfg.hold_s / cfg.period)
        # it held (the last command, hold_s long), then sent nothing at all
        assert robot.commands_sent == new_at_stale
        assert robot.link.stats()["sent"][topic] <= sent_at_stale + hold_ticks
        last_before = robot.sent_log[-1][1].copy()

        proc = start_sim_robot(port, log=tmp_path / "second.log")  # a new robot, at its home pose
        drive(engine, frames_until, 120.0, operator, stop=lambda tick: "robot_recovered" in events(), realtime=True)
        assert "robot_recovered" in events() and not robot.stale
        t_back = max(t for t, _, _ in robot.sent_log)
        drive(engine, frames_until, 1.0, operator, realtime=True)
        after = [(s, m) for t, s, m in robot.sent_log if t > t_back]
        assert len(after) > 20  # commanding again
        first, measured = after[0]
        step = cfg.max_joint_speed * cfg.period
        assert np.abs(first - measured).max() <= step + 1e-9  # from where the arm is, not a jump
        assert np.abs(measured - last_before).max() > 10 * step  # ... which is not where it was told
        assert np.abs(np.diff([s for s, _ in after], axis=0)).max() <= step + 1e-9
    finally:
        engine.close()
        proc.kill()
        proc.wait(60)


def test_without_object_poses_or_contacts_those_criteria_cannot_be_checked():
    sc = load_scenario(PICK_PLACE)
    cfg = parse_config({"endpoint": endpoint(free_port()), "objects": False, "contacts": False}, "test")
    far = SimRobot(sc.scene, cfg)
    thread = threading.Thread(target=far.run, daemon=True)
    thread.start()
    pipe = build(
        PipelineSpec(
            scenario=sc,
            robot=RobotSpec(
                "ros2", {"endpoint": cfg.endpoint, "objects": False, "contacts": False, "connect_timeout_s": 60.0}
            ),
        )
    )
    engine, frames_until = pipe.engine, pipe.frames_until
    try:
        watch = Watch(engine)
        engine.observers.append(watch)
        drive(engine, frames_until, 0.3, realtime=True)
        # guards use the scene's positions
        assert engine.world.box_position("box_a").tolist() == sc.scene.objects()["box_a"].position.tolist()
        out = {o.criterion: o for o in (c.evaluate(engine, watch, 0.3) for c in sc.criteria)}
        assert out["box_in_goal(box=box_a)"].as_dict() == {
            "criterion": "box_in_goal(box=box_a)",
            "ok": False,
            "checked": False,
            "why": "cannot be checked: box_a's state is not observed by this robot backend (no physics)",
        }
        assert out["no_collision"].why == (
            "cannot be checked: contact is not observed by this robot backend (no physics)"
        )
        assert out["no_safety_stop"].ok and out["no_safety_stop"].checked
    finally:
        engine.close()
        far.stop()
        thread.join(10)
        far.close()
