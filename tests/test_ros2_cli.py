"""The ROS 2 commands at the command line: bad input is one line and exit 2."""

import sys

import pytest

from gesturefsm.cli import main


def test_without_the_ros2_extra_one_line_names_the_install_command(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "zenoh", None)  # as if eclipse-zenoh were not installed
    assert main(["sim-robot", "--ros2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["the ros2 robot backend needs eclipse-zenoh: pip install -e '.[ros2]'"]
    assert main(["run", "examples/pick_place.yaml", "--robot", "ros2"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == err[0]


def test_an_unknown_backend_or_a_bad_robot_file_is_one_line(tmp_path, capsys):
    assert main(["run", "examples/pick_place.yaml", "--robot", "ros3"]) == 2
    assert capsys.readouterr().err.strip() == (
        "--robot: unknown robot backend 'ros3'; did you mean 'ros2'? (known: kinematic, ros2, sim)"
    )
    bad = tmp_path / "arm.yaml"
    bad.write_text("rate_hz: 100\nstale_s: 0.001\n")
    assert main(["run", "examples/pick_place.yaml", "--robot", f"ros2:{bad}"]) == 2
    assert capsys.readouterr().err.strip() == f"{bad}:2: robot (ros2).stale_s must be >= 0.01, got 0.001"


def test_a_scene_names_its_robot_and_check_validates_it(tmp_path, capsys):
    pytest.importorskip("rosbags")
    scene = tmp_path / "scene.yaml"
    scene.write_text(
        "version: 1\nboxes: [{name: b, position: [0.5, 0, 0.025]}]\n"
        "robot: {backend: ros2, command: twist, stale_s: 0.5}\n"
    )
    assert main(["check", str(scene)]) == 0
    scene.write_text(
        "version: 1\nboxes: [{name: b, position: [0.5, 0, 0.025]}]\nrobot: {backend: ros2, comand: twist}\n"
    )
    assert main(["check", str(scene)]) == 2
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith(
            "scene.yaml:3: robot (ros2): unknown field 'comand'; did you mean 'command'? (allowed: arm, endpoint, "
            "listen, security, multicast, keys, namespace, domain, command, rate_hz, joints, topics, base_frame, twist, tool, "
            "objects, contacts, stale_s, trust_s, hold_s, connect_timeout_s, max_joint_speed, max_tool_speed)"
        )
    )
