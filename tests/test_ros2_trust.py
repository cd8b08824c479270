"""Every message trusted only once checked, tried as a stranger on loopback would: object poses
that jump, leave the table or come from a second publisher; another controller's tool commands;
a second controller on one sim-robot; samples too big to read. Real Zenoh sessions, no fakes."""

import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")

from ros2_peers import FarSide, config, wait_for  # noqa: E402

from gesturefsm.robot.robotspec import RobotSpec  # noqa: E402
from gesturefsm.robot.ros2.backend import Ros2Arm, open_ros2  # noqa: E402
from gesturefsm.robot.ros2.link import MAX_SAMPLE_BYTES, Link  # noqa: E402
from gesturefsm.robot.ros2.messages import JOINT_STATE, POSE  # noqa: E402
from gesturefsm.robot.scene import load_scene  # noqa: E402
from gesturefsm.runs.runner import run  # noqa: E402
from gesturefsm.scenario.spec import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "scenes" / "pick_place.yaml")


class Publisher:
    """A stranger's Zenoh session on the robot's endpoint, putting samples on one topic in a thread."""

    def __init__(self, cfg, topic: str, typename: str, payload: bytes, hz: float = 300.0):
        self.link = Link(cfg)  # a client of the sim-robot, as anyone on the network could be
        self.put = self.link.publisher(topic, typename)
        self.payload, self.period = payload, 1.0 / hz
        self._stop = threading.Event()
        self.sent = 0
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            self.put(self.payload)
            self.sent += 1

    def close(self) -> None:
        self._stop.set()
        self._thread.join(10)
        self.link.close()


def test_a_strangers_box_pose_at_its_goal_never_makes_a_run_pass():
    cfg = config()
    sc = load_scenario(ROOT / "examples" / "pick_place.yaml")
    far = FarSide(cfg, sc.scene)
    goal = sc.scene.boxes[0].goal.center
    topic = cfg.topic("objects").format(name="box_a")
    fake = Publisher(cfg, topic, POSE, far.robot.codec.pose(goal))
    try:
        wait_for(lambda: fake.sent > 10, what="the stranger's poses")
        r = run(sc, robot=RobotSpec("ros2", {"endpoint": cfg.endpoint, "connect_timeout_s": 60.0}, "test"))
    finally:
        fake.close()
        far.close()
    assert not r.success
    box = next(o for o in r.criteria if o.criterion == "box_in_goal(box=box_a)")
    assert not box.checked and box.why.startswith(
        "cannot be believed: box_a's reported state contradicted itself (two publishers at once"
    ), box.why
    faults = [e for _, e in r.safety_events if e.startswith("robot_fault")]
    assert faults and faults[0].startswith(f"robot_fault: {topic}: "), r.safety_events


@pytest.mark.parametrize(
    "where, why",
    [
        ([5.0, 5.0, 5.0], "a box at [5.0, 5.0, 5.0], not on or above the table"),
        ([0.55, -0.2, -3.0], "a box at [0.55, -0.2, -3.0], not on or above the table"),
        ([1e30, 0.0, 0.0], "not on or above the table"),
    ],
)
def test_a_box_pose_off_the_table_is_refused_and_the_box_no_longer_believed(where, why):
    cfg = config(contacts=False)
    far = FarSide(cfg, SCENE)
    robot = open_ros2(SCENE, cfg)
    try:
        wait_for(lambda: robot.world.observes("box_a"), what="the box's pose")
        far.robot.link.publisher(cfg.topic("objects").format(name="box_a"), POSE)(far.robot.codec.pose(where))
        wait_for(lambda: robot.world.contradicted("box_a") is not None, what="the contradiction")
        assert why in robot.world.contradicted("box_a")
        assert not robot.world.observes("box_a")  # guards fall back on the scene, criteria cannot believe it
        events = robot.arm.events()
        assert any(e.startswith("fault: /objects/box_a/pose: ") and why in e for e in events), events
    finally:
        robot.close()
        far.close()


def test_another_controllers_tool_command_is_a_fault_naming_the_topic():
    cfg = config()
    far = FarSide(cfg, SCENE)
    arm = Ros2Arm(cfg)
    stranger = Publisher(cfg, cfg.topic("tool"), cfg.tool_type, arm.codec.tool(True), hz=20.0)
    try:
        seen: list[str] = []
        wait_for(lambda: seen.extend(arm.events()) or any("another controller" in e for e in seen), what="the fault")
        (event,) = [e for e in seen if "another controller" in e]
        assert event == (
            f"fault: {cfg.topic('tool')}: another controller publishes here (its zenoh id: {stranger.link.zid})"
        )
    finally:
        stranger.close()
        arm.close()
        far.close()


def test_a_sim_robot_takes_one_controller_and_names_the_second():
    cfg = config()
    far = FarSide(cfg, SCENE, record=True)
    first, second = Ros2Arm(cfg), None
    q0 = first.q()
    stop = threading.Event()

    def command_on() -> None:  # the first controller holds the arm where it is, a command a period
        while not stop.wait(first.period):
            first.step(q0)

    holding = threading.Thread(target=command_on, daemon=True)
    holding.start()
    try:
        second = Ros2Arm(cfg)  # its reset and its commands come while the first still commands
        refused = lambda: far.robot.stats()["rejected"].get(cfg.topic("position"), 0)  # noqa: E731

        def second_commands() -> bool:  # a command a period, until the far side has refused some
            second.step(q0 + 0.01)
            time.sleep(second.period)
            return refused() >= 3

        wait_for(second_commands, what="the second's commands refused")
        assert second.link.zid in far.robot.stats()["second_controllers"]
        stats = far.robot.stats()
        assert "from a second controller: two publishers at once" in stats["last_error"][cfg.topic("position")]
        assert np.abs(far.robot.sim.q() - q0).max() < 0.01  # the arm never went where the second asked
    finally:
        stop.set()
        holding.join(10)
        for a in (first, second):
            if a is not None:
                a.close()
        far.close()


def test_a_sample_too_big_to_read_is_refused_unread():
    cfg = config()
    far = FarSide(cfg, SCENE)
    arm = Ros2Arm(cfg)
    big = Publisher(cfg, cfg.topic("joint_states"), JOINT_STATE, b"\0\1\0\0" + bytes(MAX_SAMPLE_BYTES + 1), hz=20.0)
    try:
        wait_for(lambda: arm.link.stats()["rejected"].get(cfg.topic("joint_states"), 0) >= 3, what="refusals")
        why = arm.link.stats()["last_error"][cfg.topic("joint_states")]
        assert why == f"a sample of {MAX_SAMPLE_BYTES + 5} bytes, over the limit of {MAX_SAMPLE_BYTES}: not read"
        assert not arm.stale  # the arm's own states still come, and are believed
        assert [e for e in arm.events() if "over the limit" in e] == [f"fault: {cfg.topic('joint_states')}: {why}"]
    finally:
        big.close()
        arm.close()
        far.close()


def test_contacts_from_a_second_publisher_leave_no_collision_unbelievable():
    cfg = config()
    far = FarSide(cfg, SCENE)
    robot = open_ros2(SCENE, cfg)
    fake = Publisher(cfg, cfg.topic("contacts"), "std_msgs/msg/String", far.robot.codec.contacts([]), hz=50.0)
    try:
        wait_for(lambda: robot.world.contradicted("contacts") is not None, what="the contradiction")
        assert robot.world.contradicted("contacts").startswith("two publishers at once")
        from gesturefsm.scenario.criteria import KINDS

        assert KINDS.get("no_collision").relies_on({}) == "contacts"  # so the criterion cannot be believed
    finally:
        fake.close()
        robot.close()
        far.close()
