"""A simulated person who keeps a pose until the arm answers, as people do."""

from pathlib import Path

import numpy as np
import pytest

from gesturefsm.errors import ConfigError
from gesturefsm.robot.scene import load_scene
from gesturefsm.scenario.operator import PATIENCE_S, Operator

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "scenes" / "pick_place.yaml")


def person(script: list[dict]) -> Operator:
    """An expert operator: it neither hesitates before a step nor flashes a wrong pose first."""
    return Operator(script, SCENE, "expert")


def step_done_at(op: Operator, held_from: float | None, seconds: float = 10.0) -> float:
    """Drive the operator alone at 100 Hz, the tool holding something from ``held_from`` s after its
    first step began; how long after it began that step was done."""
    start = None
    for k in range(1, int(seconds * 100)):
        t = k / 100
        if start is None and op._step_state.get("started"):
            start = op.started_step_at
        held = held_from is not None and start is not None and t - start >= held_from
        op.observe(np.zeros(3), "idle", SCENE.mapping, "box_a" if held else None)
        op.frames_until(t)
        if op.step_i >= 1:
            return t - (op.started_step_at if start is None else start)
    raise AssertionError("the step never ended")


def test_a_pose_until_held_is_kept_until_the_tool_holds_something():
    op = person([{"pose": "grab", "seconds": 0.4, "until": "held"}, {"wait": 1}])
    assert 1.5 <= step_done_at(op, held_from=1.5) < 1.8


def test_a_pose_the_arm_never_answers_is_given_up_after_the_patience():
    op = person([{"pose": "grab", "seconds": 0.4, "until": "held", "patience": 1.0}, {"wait": 1}])
    assert 1.4 <= step_done_at(op, held_from=None) < 1.7
    assert any("did not answer the grab" in msg for _, msg in op.log)


def test_until_released_waits_for_the_tool_to_hold_nothing():
    op = person([{"pose": "open_hand", "seconds": 0.5, "until": "released"}, {"wait": 1}])
    # the tool holds nothing from the start: the pose is shown for its seconds and no longer
    assert step_done_at(op, held_from=None) < 0.5 + 0.3
    op = person([{"pose": "open_hand", "seconds": 0.5, "until": "released"}, {"wait": 1}])
    assert step_done_at(op, held_from=0.0) > 0.5 + PATIENCE_S - 0.05  # held all along: patience runs out


def test_a_pose_without_until_is_shown_for_its_seconds_only():
    op = person([{"pose": "grab", "seconds": 0.4}, {"wait": 1}])
    assert step_done_at(op, held_from=None) < 0.1  # planned at once; the hand shows it for 0.4 s


def test_a_misspelt_until_names_the_choices_and_the_closest():
    with pytest.raises(ConfigError, match=r"pose.until must be held or released, got 'hold'; did you mean 'held'\?"):
        Operator([{"pose": "grab", "until": "hold"}], SCENE)


def test_the_shipped_tasks_keep_their_grab_until_the_arm_takes_it():
    import yaml

    for task in ("pick_place", "drawer"):
        script = yaml.safe_load((ROOT / "examples" / f"{task}.yaml").read_text())["operator"]["script"]
        poses = {s["pose"]: s.get("until") for s in script if "pose" in s}
        assert poses == {"grab": "held", "open_hand": "released"}, task


def test_a_person_who_flashes_a_wrong_pose_does_so_before_the_pose_not_while_keeping_it():
    from dataclasses import replace

    op = person([{"pose": "grab", "seconds": 0.4, "until": "held", "patience": 1.0}, {"wait": 1}])
    op.skill = replace(op.skill, mistake=1.0)  # a wrong pose before every pose step
    shown = []
    for k in range(1, 400):
        op.observe(np.zeros(3), "idle", SCENE.mapping, None)
        shown += [f.label for f in op.frames_until(k / 100) if op.step_i == 0]
    first_grab = shown.index("grab")
    assert set(shown[:first_grab]) - {None} <= {"open_hand", "point", "victory"}  # the flash, then the fist
    assert set(shown[first_grab:]) <= {"grab", None}  # kept (unlabelled while kept on), never flashed again
