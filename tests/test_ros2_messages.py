"""ROS 2 messages in CDR, their Zenoh keys, and the backend's configuration (no transport)."""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from gesturefsm.errors import ConfigError  # noqa: E402
from gesturefsm.robot.armfile import load_arm, shipped_arms  # noqa: E402
from gesturefsm.robot.robotspec import parse_robot, robot_from_cli  # noqa: E402
from gesturefsm.robot.ros2.config import LBR_JOINTS, load_config, parse_config  # noqa: E402
from gesturefsm.robot.ros2.messages import STRING, BadMessage, Codec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_keys_follow_zenoh_bridge_ros2dds_by_default_and_rmw_zenoh_on_request():
    c = Codec(parse_config({}, "x"))
    assert c.key("/lbr/joint_states", "sensor_msgs/msg/JointState") == "lbr/joint_states"
    assert Codec(parse_config({"namespace": "/bot1"}, "x")).key("/chatter", STRING) == "bot1/chatter"
    rmw = Codec(parse_config({"keys": "rmw_zenoh", "domain": 2}, "x"))
    # the example of rmw_zenoh's design document, hash and all
    assert rmw.key("/chatter", STRING) == (
        "2/chatter/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    )
    assert rmw.key("/chatter", STRING, subscribe=True) == "2/chatter/std_msgs::msg::dds_::String_/*"
    att = rmw.attachment()
    assert len(att) == 8 + 8 + 1 + 16 and att[16] == 16 and int.from_bytes(att[:8], "little") == 1


def test_each_message_decodes_to_what_was_encoded():
    c = Codec(parse_config({}, "x"))
    q = np.linspace(-1, 1, 7)
    got_q, got_qd = c.read_joint_state(c.joint_state(q, q * 2))
    assert np.array_equal(got_q, q) and np.array_equal(got_qd, q * 2)
    assert np.array_equal(c.read_position(c.position(q)), q)
    tq, t = c.read_trajectory(c.trajectory(q, 0.01))
    assert np.array_equal(tq, q) and abs(t - 0.01) < 1e-9
    tw = c.read_twist(c.twist([0.1, 0.2, 0.3], [0.4, 0.5, 0.6]))
    assert tw.linear.tolist() == [0.1, 0.2, 0.3] and tw.angular.tolist() == [0.4, 0.5, 0.6]
    assert tw.frame == "lbr_link_0"
    assert c.read_tool(c.tool(True)) is True and c.read_tool(c.tool(False)) is False
    assert c.read_pose(c.pose([0.5, -0.2, 0.025])).tolist() == [0.5, -0.2, 0.025]
    assert c.read_contacts(c.contacts([("link_3", "table"), ("tool", "box_a")])) == [
        ("link_3", "table"),
        ("tool", "box_a"),
    ]
    f = Codec(parse_config({"tool": {"type": "std_msgs/msg/Float64", "on": 0.0, "off": 0.08}}, "x"))
    assert f.read_tool(f.tool(True)) is True and f.read_tool(f.tool(False)) is False


def test_joint_states_are_reordered_by_name_and_refused_when_wrong():
    c = Codec(parse_config({}, "x"))
    ts = c.t
    hdr = c._header()
    names = list(reversed(LBR_JOINTS))
    msg = ts["sensor_msgs/msg/JointState"](
        header=hdr, name=names, position=np.arange(7.0), velocity=np.zeros(0), effort=np.zeros(0)
    )
    q, qd = c.read_joint_state(c.encode(msg, "sensor_msgs/msg/JointState"))
    assert q.tolist() == list(reversed(range(7))) and qd is None
    bad = ts["sensor_msgs/msg/JointState"](
        header=hdr, name=["a1", "a2"], position=np.zeros(2), velocity=np.zeros(0), effort=np.zeros(0)
    )
    with pytest.raises(BadMessage, match="joints lbr_A1, .* missing"):
        c.read_joint_state(c.encode(bad, "sensor_msgs/msg/JointState"))
    with pytest.raises(BadMessage, match="not a CDR"):
        c.read_joint_state(b"\xff\xff junk")
    with pytest.raises(BadMessage, match="cannot decode"):
        c.read_joint_state(c.tool(True))  # a Bool where a JointState belongs
    with pytest.raises(BadMessage, match="not finite"):
        c.read_position(c.position(np.full(7, np.nan)))
    with pytest.raises(BadMessage, match="7 joints"):
        c.read_position(c.position(np.zeros(6)))
    with pytest.raises(BadMessage, match="frame 'world'"):
        c.read_pose(Codec(parse_config({"base_frame": "world"}, "x")).pose([0, 0, 0]))


def test_a_bad_configuration_names_file_line_and_field(tmp_path):
    p = tmp_path / "arm.yaml"
    p.write_text("endpoint: tcp/10.0.0.2:7447\ncommand: velocity\n")
    with pytest.raises(
        ConfigError,
        match=r"arm.yaml:2: robot \(ros2\).command must be one of position, "
        r"trajectory, twist, got 'velocity'",
    ):
        load_config(str(p))
    p.write_text("topics:\n  joint_state: /js\n")
    with pytest.raises(ConfigError, match=r"arm.yaml:2: .*unknown field 'joint_state'; did you mean 'joint_states'"):
        load_config(str(p))
    with pytest.raises(ConfigError, match="endpoint must be a Zenoh locator"):
        parse_config({"endpoint": "192.168.1.2"}, "x")
    with pytest.raises(ConfigError, match="the iiwa's 7 joint names"):
        parse_config({"joints": ["a", "b"]}, "x")
    with pytest.raises(ConfigError, match="topics.position is needed for command: position"):
        parse_config({"topics": {"position": None}}, "x")
    with pytest.raises(ConfigError, match="unknown robot backend 'ros3'; did you mean 'ros2'"):
        robot_from_cli("ros3")
    with pytest.raises(ConfigError, match="scene.robot.backend: unknown robot backend 'simm'; did you mean 'sim'"):
        parse_robot({"backend": "simm"}, "s.yaml", 3, "scene.robot")


def test_shipped_robot_configurations_parse():
    lbr = load_config(str(ROOT / "robots" / "lbr.yaml"))
    assert lbr == parse_config({}, "defaults")  # the file is the defaults, written out
    icube = load_config(str(ROOT / "robots" / "iiwa_ros2.yaml"))
    assert icube.command == "trajectory" and icube.topic("trajectory") == "/iiwa_arm_controller/joint_trajectory"
    assert icube.joints[0] == "joint_a1"
    spec = robot_from_cli(f"ros2:{ROOT / 'robots' / 'iiwa_ros2.yaml'}")
    assert spec.backend == "ros2" and spec.options["command"] == "trajectory"


def test_the_tool_pose_quaternion_matches_scipys():
    from scipy.spatial.transform import Rotation

    from gesturefsm.robot.ros2.backend import quat_xyzw

    for i in range(500):
        R = Rotation.random(random_state=i)
        want = R.as_quat() * np.sign(R.as_quat()[3])
        assert np.allclose(quat_xyzw(R.as_matrix()), want, atol=1e-9)
    for half_turn in ([1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0]):  # the trace-negative branches
        assert np.allclose(np.abs(quat_xyzw(Rotation.from_quat(half_turn).as_matrix())), half_turn)


def test_a_configuration_for_another_arm_takes_its_urdfs_joint_names_and_root():
    panda = parse_config({"arm": "panda"}, "panda_ros2.yaml")
    assert panda.model.name == "panda"
    assert panda.joints == tuple(panda.model.joint_names) and len(panda.joints) == 7
    assert panda.base_frame == panda.model.urdf.root
    if shipped_arms().get("so101").available:  # five joints: the messages carry five
        so101 = Codec(parse_config({}, "x", arm=load_arm("so101")))
        assert len(so101.read_position(so101.position(np.zeros(5)))) == 5
        with pytest.raises(BadMessage, match="Float64MultiArray: 7 values, the arm has 5 joints"):
            so101.read_position(so101.position(np.zeros(7)))
    with pytest.raises(ConfigError, match=r"x: robot \(ros2\).joints must be the panda's 7 joint names"):
        parse_config({"arm": "panda", "joints": ["a"]}, "x")
    with pytest.raises(ConfigError, match=r"x: arm: unknown arm 'pandaa'; did you mean 'panda'"):
        parse_config({"arm": "pandaa"}, "x")


def test_a_joint_state_naming_a_joint_twice_is_refused():
    c = Codec(parse_config({}, "x"))
    m = c.t["sensor_msgs/msg/JointState"](
        header=c._header(""),
        name=[*LBR_JOINTS, "lbr_A1"],
        position=np.zeros(8),
        velocity=np.zeros(0),
        effort=np.zeros(0),
    )
    with pytest.raises(BadMessage, match="JointState.position: joint lbr_A1 named twice"):
        c.read_joint_state(c.encode(m, "sensor_msgs/msg/JointState"))
