"""One set of safety limits: a behaviour's settings and a robot configuration refuse the same
absurd value at its line, and the defaults come from one place."""

from pathlib import Path

import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.machine.behaviour import DEFAULT_SETTINGS
from gesturefsm.robot.ros2.config import Ros2Config, parse_config
from gesturefsm.safety_limits import BEHAVIOUR, ROBOT, TOOL_SPEED
from gesturefsm.yamlio import load_yaml

ROOT = Path(__file__).resolve().parents[1]


def behaviour_with(tmp_path, settings: str) -> Path:
    src = (ROOT / "behaviours" / "thesis.yaml").read_text()
    head, rest = src.split("settings:\n", 1)
    body = rest.split("initial:", 1)[1]
    p = tmp_path / "b.yaml"
    abs_refs = head.replace("../gestures/", f"{ROOT}/gestures/").replace("../scenes/", f"{ROOT}/scenes/")
    p.write_text(abs_refs + "settings:\n" + settings + "initial:" + body)
    return p


def line_of(p: Path, text: str) -> int:
    return next(i for i, ln in enumerate(p.read_text().splitlines(), 1) if text in ln)


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("max_speed", "1e9", "behaviour.settings.max_speed must be <= 1.0, got 1000000000.0"),
        ("stale_s", "1e9", "behaviour.settings.stale_s must be <= 1.0, got 1000000000.0"),
        ("max_speed", "0", "behaviour.settings.max_speed must be >= 0.001, got 0.0"),
        ("min_confidence", "3", "behaviour.settings.min_confidence must be <= 1.0, got 3.0"),
    ],
)
def test_check_refuses_a_behaviour_that_switches_a_limit_off_at_its_line(tmp_path, capsys, key, value, message):
    p = behaviour_with(tmp_path, f"  debounce_s: 0.1\n  {key}: {value}\n")
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{p}:{line_of(p, key + ':')}: {message}"]


def test_a_robot_configuration_refuses_the_same_values_with_the_same_bounds(tmp_path):
    cfg = tmp_path / "robot.yaml"
    cfg.write_text("command: position\nmax_tool_speed: 1e9\n")
    with pytest.raises(ConfigError) as e:
        parse_config(load_yaml(cfg), str(cfg))
    assert str(e.value) == f"{cfg}:2: robot (ros2).max_tool_speed must be <= 1.0, got 1000000000.0"
    with pytest.raises(ConfigError, match=r"max_joint_speed must be <= 3.14159"):
        parse_config({"max_joint_speed": 100}, "robot.yaml")


def test_the_defaults_are_the_limits_and_the_shipped_files_sit_within_them():
    assert DEFAULT_SETTINGS["max_speed"] == Ros2Config().max_tool_speed == TOOL_SPEED.default
    for key, lim in BEHAVIOUR.items():
        assert lim.lo <= DEFAULT_SETTINGS[key] <= lim.hi
    for key, lim in ROBOT.items():
        assert getattr(Ros2Config(), key) == lim.default
    for robot in (ROOT / "gesturefsm" / "shipped" / "robots").glob("*.yaml"):
        parse_config(load_yaml(robot), str(robot))
