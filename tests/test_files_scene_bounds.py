"""Absurd scene values are refused by ``check`` at their line, and ``run`` says the same (file:line)."""

from pathlib import Path

import pytest

from gesturefsm.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _one_line(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize(
    "scene, old, new, message",
    [
        (
            "drawer.yaml",
            "size: [0.30, 0.30, 0.30]",
            "size: [1e308, 0.30, 0.30]",
            "s.yaml:9: object 'drawer'.size must be at most 5 m, got [1e+308, 0.3, 0.3]",
        ),
        (
            "pick_place.yaml",
            "position: [0.55, -0.20, 0.025]",
            "position: [1e300, -0.20, 0.025]",
            "s.yaml:9: object 'box_a'.position must be within 10 m of the robot base, got [1e+300, -0.2, 0.025]",
        ),
        ("pick_place.yaml", "zone: 0.03", "zone: 1e300", "s.yaml:10: object 'box_a'.zone must be <= 1.0, got 1e+300"),
        (
            "pick_place.yaml",
            "home: [0.5, 0.0, 0.15]",
            "home: [0.5, 0.0, -1e200]",
            "s.yaml:18: scene.poses.home must be within 10 m of the robot base, got [0.5, 0.0, -1e+200]",
        ),
        (
            "drawer.yaml",
            "travel: 0.20",
            "travel: 1e9",
            "s.yaml:12: object 'drawer'.travel must be <= 1.0, got 1000000000.0",
        ),
    ],
)
def test_check_and_run_refuse_an_absurd_scene_value_at_its_line(tmp_path, capsys, scene, old, new, message):
    text = (ROOT / "scenes" / scene).read_text()
    assert text.count(old) >= 1
    f = tmp_path / "s.yaml"
    f.write_text(text.replace(old, new, 1))
    assert _one_line(capsys, ["check", str(f)]).replace(str(f), "s.yaml") == message
    # the scenario that uses the scene stops at the same line, before the robot starts
    example = (ROOT / "examples" / scene).read_text().replace(f"../scenes/{scene}", str(f))
    ex = tmp_path / "e.yaml"
    ex.write_text(example.replace("../behaviours/", f"{ROOT}/behaviours/"))
    assert _one_line(capsys, ["run", str(ex)]).replace(str(f), "s.yaml") == message


def test_the_shipped_scenes_are_within_the_bounds(capsys):
    for f in sorted((ROOT / "scenes").glob("*.yaml")):
        assert main(["check", str(f)]) == 0, capsys.readouterr().err


def test_a_bad_move_the_operator_plans_is_an_error_at_its_script_step():
    """What the operator plans from the scene is checked like a script step, and an error names
    the scenario file and the line of the step being performed (it said ``<operator>: step 4``)."""
    from gesturefsm.errors import ConfigError
    from gesturefsm.robot.scene import load_scene
    from gesturefsm.scenario.operator import Operator
    from gesturefsm.yamlio import loads

    script = loads("script:\n  - {reach: box_a}\n  - {pose: grab, seconds: 0.4}\n", "ex.yaml")["script"]
    op = Operator(script, load_scene(ROOT / "scenes" / "pick_place.yaml"), where="ex.yaml")
    with pytest.raises(ConfigError) as e:
        op.perform({"rest": float("nan")})
    assert str(e.value) == "ex.yaml:2: rest must be a non-negative number, got nan"
