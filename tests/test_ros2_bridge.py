"""The ROS 2 backend and sim-robot over real Zenoh sessions on loopback (no multicast scouting).

Each command style round-trips (what sim-robot decodes equals what the backend
sent); malformed or wrongly-typed samples are counted and refused on both sides,
never applied; no command leaves before the first joint state, and none jumps.
"""

import threading
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")

from ros2_peers import FarSide, config, endpoint, free_port, wait_for  # noqa: E402

from gesturefsm.errors import DeviceError  # noqa: E402
from gesturefsm.robot.arm import Arm  # noqa: E402
from gesturefsm.robot.armfile import load_arm, shipped_arms  # noqa: E402
from gesturefsm.robot.ros2.backend import Ros2Arm, open_ros2  # noqa: E402
from gesturefsm.robot.world import TaskWorld  # noqa: E402
from gesturefsm.robot.ros2.config import parse_config  # noqa: E402
from gesturefsm.robot.ros2.link import Link  # noqa: E402
from gesturefsm.robot.ros2.messages import FLOAT64_ARRAY, JOINT_STATE  # noqa: E402
from gesturefsm.robot.scene import load_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "scenes" / "pick_place.yaml")


@pytest.mark.parametrize("style", ["position", "trajectory", "twist"])
def test_each_command_style_round_trips(style):
    cfg = config(command=style)
    far = FarSide(cfg, SCENE, record=True)
    robot = Ros2Arm(cfg)
    try:
        q0 = robot.q()
        assert np.allclose(q0, far.robot.sim.q(), atol=1e-6)  # the state is the far side's
        goal = q0 + np.array([0.2, -0.1, 0.1, 0.15, 0.0, -0.1, 0.05])
        for i in range(40):  # one at a time: a burst would let Zenoh drop superseded commands
            robot.step(goal)
            wait_for(lambda i=i: len([x for x in far.robot.rx.log if x[0] == style]) > i, what=f"{style} command {i}")
        got = [v for s, v in far.robot.rx.log if s == style]
        sent = [s for _, s, _ in robot.sent_log]
        assert len(sent) == 40
        for a, b in zip(sent, got):
            if style == "position":
                assert np.array_equal(a, b)
            elif style == "trajectory":
                assert np.array_equal(a, b[0]) and abs(b[1] - cfg.period) < 1e-9  # one point, one tick ahead
            else:
                assert np.array_equal(a[0], b.linear) and np.array_equal(a[1], b.angular)
                assert b.frame == cfg.base_frame
        if style != "twist":
            # the first command starts at the measured joints, each next one a period's travel on
            steps = np.diff([q0] + sent, axis=0)
            assert np.abs(steps).max() <= cfg.max_joint_speed * cfg.period + 1e-9
            wait_for(lambda: np.abs(robot.q() - sent[-1]).max() < 0.02, what="the far arm to follow")
        else:
            lin = np.array([s[0] for s in sent]) * cfg.twist_scale[0]
            assert np.linalg.norm(lin, axis=1).max() <= cfg.max_tool_speed + 1e-9
            wait_for(lambda: np.abs(robot.q() - q0).max() > 0.01, what="the far arm to move under twists")
    finally:
        robot.close()
        far.close()


def test_the_tool_switches_on_the_far_side_and_objects_come_back():
    cfg = config()
    far = FarSide(cfg, SCENE, record=True)
    robot = open_ros2(SCENE, cfg)
    arm, world = robot.arm, robot.world
    try:
        # both backends keep the two protocols: the sim is arm and world at once
        assert isinstance(arm, Arm) and isinstance(world, TaskWorld)
        assert isinstance(far.robot.sim, Arm) and isinstance(far.robot.sim, TaskWorld)
        wait_for(lambda: world.observes("box_a") and world.observes("box_b"), what="object poses")
        assert np.allclose(world.box_position("box_a"), far.robot.sim.box_position("box_a"), atol=1e-4)
        arm.set_tool(True)
        assert world.attach() is None  # nothing in the tool's zone: held nothing
        wait_for(lambda: ("tool", True) in far.robot.rx.log, what="the tool on")
        arm.set_tool(False)
        assert world.release() is None
        wait_for(lambda: ("tool", False) in far.robot.rx.log, what="the tool off")
        wait_for(lambda: world.contacts() is not None, what="contacts reported")
    finally:
        robot.close()
        far.close()


def test_no_joint_state_means_no_robot_and_a_clear_error():
    cfg = config(connect_timeout_s=0.5)
    with pytest.raises(
        DeviceError,
        match=r"zenoh: nothing answered at tcp/127.0.0.1:\d+ within 0.5 s \(or it refused our credentials\): is the "
        r"robot's zenoh-bridge-ros2dds \(or gesturefsm sim-robot --ros2\) running",
    ):
        Ros2Arm(cfg)
    arm = Link(cfg, listen=True)  # something answers, but no arm publishes
    try:
        with pytest.raises(
            DeviceError,
            match=r"no sensor_msgs/msg/JointState on /lbr/joint_states \(Zenoh key "
            r"lbr/joint_states\) within 0.5 s from tcp/127.0.0.1:\d+: is the "
            r"robot's zenoh-bridge-ros2dds \(or gesturefsm sim-robot --ros2\) running",
        ):
            Ros2Arm(cfg)
    finally:
        arm.close()


def test_malformed_and_wrongly_typed_samples_are_counted_and_never_applied():
    cfg = config()
    # a hand-made robot: it listens where a robot would and publishes one good state, then junk
    arm = Link(cfg, listen=True)
    c = arm.codec
    state = arm.publisher(cfg.topic("joint_states"), JOINT_STATE, must_arrive=True)
    good = np.linspace(-0.5, 0.5, 7)
    stop = threading.Event()

    def keep_publishing():
        while not stop.wait(0.01):
            state(c.joint_state(good))

    t = threading.Thread(target=keep_publishing, daemon=True)
    t.start()
    robot = Ros2Arm(cfg)
    try:
        stop.set()
        t.join()
        good = good + 0.01  # the last good one (a plausible move): once here, all before it are
        state(c.joint_state(good))
        wait_for(lambda: np.array_equal(robot.q(), good), what="the last good state")
        n0 = robot.link.stats()["received"][cfg.topic("joint_states")]
        state(b"\x00\x01\x00\x00\x05")  # truncated
        state(c.tool(True))  # a Bool, not a JointState
        state(c.joint_state(np.full(7, np.inf)))  # not finite
        state(other_arms_codec(cfg).joint_state(np.zeros(7)))  # another arm's joint names
        wait_for(lambda: robot.link.stats()["rejected"].get(cfg.topic("joint_states"), 0) == 4, what="4 refusals")
        assert robot.link.stats()["received"][cfg.topic("joint_states")] == n0
        assert np.array_equal(robot.q(), good)  # none of them was applied
        assert "missing" in robot.link.stats()["last_error"][cfg.topic("joint_states")]
    finally:
        robot.close()
        arm.close()


def other_arms_codec(cfg):
    from gesturefsm.robot.ros2.messages import Codec

    return Codec(cfg.with_(joints=tuple(f"joint_a{i}" for i in range(1, 8))))


def test_sim_robot_refuses_bad_commands_and_does_not_move():
    cfg = config()
    far = FarSide(cfg, SCENE, record=True)
    robot = Ros2Arm(cfg)
    try:
        q0 = far.robot.sim.q()
        pub = robot.link.publisher(cfg.topic("position"), FLOAT64_ARRAY, must_arrive=True)
        pub(robot.codec.position(q0 + 1.0)[:20])  # cut short
        pub(robot.codec.position(np.full(7, np.nan)))  # not finite
        pub(robot.codec.position(np.zeros(3)))  # three joints
        pub(robot.codec.tool(True))  # a Bool on the command topic
        wait_for(lambda: far.robot.stats()["rejected"].get(cfg.topic("position"), 0) == 4, what="4 refusals")
        steps = far.robot.steps
        wait_for(lambda: far.robot.steps > steps + 20, what="20 more steps")
        assert np.abs(far.robot.sim.q() - q0).max() < 1e-3  # the arm stayed where it was
        assert far.robot.rx.log == []
    finally:
        robot.close()
        far.close()


def test_a_pause_holds_then_goes_quiet_and_commands_restart_from_the_measured_joints():
    cfg = config(hold_s=0.05)
    far = FarSide(cfg, SCENE, record=True)
    robot = Ros2Arm(cfg)
    topic = cfg.topic("position")
    try:
        q0 = robot.q()
        goal = q0 + 0.3

        def step_and_wait():  # each command arrives before the next leaves (no burst to drop from)
            robot.step(goal)
            n = robot.link.stats()["sent"][topic]
            wait_for(lambda: len(far.robot.rx.log) == n, what=f"command {n}")

        for _ in range(10):
            step_and_wait()
        last = robot.sent_log[-1][1]
        robot.pause("hand lost")
        for _ in range(30):
            step_and_wait()  # the loop goes on; the arm must not be commanded
        held = robot.link.stats()["sent"][topic] - 10
        assert held == round(cfg.hold_s / cfg.period) and len(robot.sent_log) == 10
        assert all(np.array_equal(v, last) for _, v in far.robot.rx.log[10:])  # the last command, repeated
        robot.pause(None)
        robot.step(goal)
        assert len(robot.sent_log) == 10  # not before the loop has restarted from the arm
        assert robot.take_resync() and not robot.take_resync()
        robot.step(goal)
        first = robot.sent_log[-1][1]
        assert np.abs(first - robot.sent_log[-1][2]).max() <= cfg.max_joint_speed * cfg.period + 1e-9
    finally:
        robot.close()
        far.close()


def test_rmw_zenoh_keys_carry_the_commands_too():
    cfg = config(keys="rmw_zenoh", domain=7)
    far = FarSide(cfg, SCENE, record=True)
    robot = Ros2Arm(cfg)
    try:
        assert robot.state_key == "7/lbr/joint_states/sensor_msgs::msg::dds_::JointState_/*"
        robot.step(robot.q() + 0.01)
        wait_for(lambda: len(far.robot.rx.log) == 1, what="one command")
        assert np.array_equal(far.robot.rx.log[0][1], robot.sent_log[0][1])
    finally:
        robot.close()
        far.close()


def test_robot_echo_shows_what_arrives_and_what_is_sent():
    from gesturefsm.robot.ros2.echo import watch

    cfg = config()
    far = FarSide(cfg, SCENE, record=True)
    robot = Ros2Arm(cfg)
    lines: list[str] = []
    done = threading.Event()
    try:
        t = threading.Thread(target=lambda: watch(cfg, SCENE, 600.0, lines.append, min_interval_s=0.0, stop=done))
        t.start()
        wait_for(lambda: any(x.startswith("<- /lbr/joint_states: q [") for x in lines), what="a joint state shown")

        def command_shown() -> bool:
            # a command a tick, as a run sends them: those before the echo's subscription has
            # reached the robot's router are not forwarded to it
            robot.step(robot.q() + 0.01)
            return any(x.startswith("-> /lbr/forward_position_controller/commands: q [") for x in lines)

        wait_for(command_shown, what="a command shown", poll=0.05)

        def switch_on() -> bool:
            # The tool is switched once, not streamed: one put before the echo's late
            # declaration has reached the robot's session is lost, so switch again.
            robot.set_tool(False)
            robot.set_tool(True)
            return "-> /lbr/tool/command: on" in lines

        wait_for(switch_on, what="the tool shown", poll=0.5)
        done.set()
        t.join()
        assert "listening: /objects/box_a/pose (geometry_msgs/msg/PoseStamped) on key objects/box_a/pose" in lines
        assert any(x.startswith("<- /objects/box_a/pose: at [+0.5500 -0.2000 +0.0250]") for x in lines)
    finally:
        robot.close()
        far.close()


def test_each_run_resets_the_sim_robot_so_a_second_one_starts_afresh():
    cfg = config()
    far = FarSide(cfg, SCENE)
    home = far.robot.sim.q()
    sim = far.robot.sim
    try:
        first = Ros2Arm(cfg)
        goal = first.q() + 0.2

        def moved_away() -> bool:
            first.step(goal)
            return np.abs(far.robot.sim.q() - home).max() > 0.05

        wait_for(moved_away, what="the arm moved away")
        with far.robot._step_lock:  # the box carried off, as a run that placed it leaves it
            sim.p.resetBasePositionAndOrientation(
                sim.bodies["box_a"], [0.3, 0.3, 0.025], [0, 0, 0, 1], physicsClientId=sim.cid
            )
        first.close()
        second = Ros2Arm(cfg)
        try:
            assert np.abs(second.q() - home).max() < 0.02  # trusted only after the reset's jump home
            assert np.allclose(far.robot.sim.box_position("box_a"), SCENE.objects()["box_a"].position, atol=0.01)
            second.step(second.q())
            assert not second.events()  # the jump home was the reset's, not a fault
        finally:
            second.close()
    finally:
        far.close()


@pytest.mark.skipif(not shipped_arms().get("ur5").available, reason="needs the arms extra (example-robot-data)")
def test_sim_robot_serves_the_arm_it_is_given_under_its_urdfs_joint_names(tmp_path):
    from ros2_peers import start_sim_robot

    port = free_port()
    proc = start_sim_robot(port, log=tmp_path / "sim-robot.log", arm="ur5")
    ur5 = parse_config({"endpoint": endpoint(port), "connect_timeout_s": 60.0}, "test", arm=load_arm("ur5"))
    try:
        robot = Ros2Arm(ur5)  # connects: the JointState names the UR5's six joints
        try:
            assert ur5.joints == (
                "shoulder_pan_joint",
                "shoulder_lift_joint",
                "elbow_joint",
                "wrist_1_joint",
                "wrist_2_joint",
                "wrist_3_joint",
            )
            assert robot.q().shape == (6,) and robot.model.name == "ur5"
            goal = robot.q() + 0.1
            wait_for(lambda: (robot.step(goal), np.abs(robot.q() - goal).max() < 0.02)[1], what="the UR5 to follow")
        finally:
            robot.close()
        with pytest.raises(  # an arm's names wrong in the configuration: said so, not "is it running?"
            DeviceError,
            match=r"no usable sensor_msgs/msg/JointState on /lbr/joint_states within 1 s from tcp/127.0.0.1:\d+: "
            r"\d+ refused, the last: JointState.position: joints lbr_A1, .* missing \(got shoulder_pan_joint",
        ):
            Ros2Arm(ur5.with_(joints=tuple(f"lbr_A{i}" for i in range(1, 7)), connect_timeout_s=1.0))
    finally:
        proc.terminate()
        proc.wait(60)
