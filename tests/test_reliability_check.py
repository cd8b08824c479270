"""``check`` catches what the run would hit: non-finite numbers, dangling names, reserved states."""

from pathlib import Path

import pytest

from gesturefsm.cli import main

ROOT = Path(__file__).resolve().parents[1]
HEAD = f"""version: 1
gestures: {ROOT}/gestures/thesis.yaml
scene: {ROOT}/scenes/all_tasks.yaml
initial: a
paths:
  demo:
    points: [{{position: [0.5, 0.0, 0.2]}}, {{position: [0.5, 0.1, 0.2]}}]
states: [a, b]
"""


def _check(tmp_path, capsys, name, text) -> str:
    f = tmp_path / name
    f.write_text(text)
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0].replace(str(f), name)


@pytest.mark.parametrize(
    "action, message",
    [
        (
            "step_move(left, nan)",
            "b.yaml:10: transition 'swipe_left.onset': step_move: argument 'distance' must be a finite "
            "number, got 'nan'",
        ),
        (
            "step_move(left, inf)",
            "b.yaml:10: transition 'swipe_left.onset': step_move: argument 'distance' must be a finite "
            "number, got 'inf'",
        ),
        (
            "set_scale(-inf)",
            "b.yaml:10: transition 'swipe_left.onset': set_scale: argument 'scale' must be a finite number, got '-inf'",
        ),
        ("play(nosuchpath)", "b.yaml:10: transition 'swipe_left.onset': play: no path 'nosuchpath' (paths: demo)"),
    ],
)
def test_check_refuses_non_finite_arguments_and_missing_paths(tmp_path, capsys, action, message):
    body = f"transitions:\n  - {{trigger: swipe_left, source: a, dest: b, actions: ['{action}']}}\n"
    assert _check(tmp_path, capsys, "b.yaml", HEAD + body) == message


@pytest.mark.parametrize("trigger", ["estop", "reset"])
def test_check_refuses_transitions_on_the_reserved_estop(tmp_path, capsys, trigger):
    body = f"transitions:\n  - {{trigger: {trigger}, source: a, dest: b}}\n"
    assert _check(tmp_path, capsys, "b.yaml", HEAD + body) == (
        f"b.yaml:10: transition '{trigger}': {trigger} is built in (every state -> estop, estop -> the initial "
        "state); a behaviour may not add transitions on it"
    )


def test_check_refuses_a_non_finite_path_point(tmp_path, capsys):
    # b reached, so that the path is the one problem (check reports every one)
    text = (
        HEAD.replace("[0.5, 0.1, 0.2]", "[0.5, .nan, 0.2]") + "transitions:\n  - {trigger: grab, source: a, dest: b}\n"
    )
    assert _check(tmp_path, capsys, "b.yaml", text).startswith(
        "b.yaml:7: path 'demo' point 2.position must be [x, y, z] of finite numbers"
    )


SCENE = """version: 1
mapping:
  workspace: w
  workspaces:
    w:
      matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
      start: [0.5, 0, 0.2]
      box: {start: [0.3, -0.2, 0.0], size: [0.4, 0.4, 0.3]}
      orientation: [1, 0, 0, 0]
boxes: []
"""


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "size: [0.4, 0.4, 0.3]",
            "size: [0.4, .nan, 0.3]",
            "s.yaml:8: workspace 'w'.box: start and size must be [x, y, z] of finite numbers, size positive",
        ),
        (
            "start: [0.3, -0.2, 0.0]",
            "start: [0.3, -.inf, 0.0]",
            "s.yaml:8: workspace 'w'.box: start and size must be [x, y, z] of finite numbers, size positive",
        ),
        (
            "orientation: [1, 0, 0, 0]",
            "orientation: [.nan, 0, 0, 1]",
            "s.yaml:6: workspace 'w'.orientation must be a quaternion [x, y, z, w]",
        ),
        (
            "start: [0.5, 0, 0.2]",
            "start: [0.5, .nan, 0.2]",
            "s.yaml:6: workspace 'w'.start must be [x, y, z] of finite numbers",
        ),
    ],
)
def test_check_refuses_a_nan_workspace(tmp_path, capsys, old, new, message):
    assert old in SCENE
    assert _check(tmp_path, capsys, "s.yaml", SCENE.replace(old, new)) == message
