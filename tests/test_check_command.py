"""`gesturefsm check` as a newcomer runs it: on folders, on many files, on the dashboard's own output."""

import json
from pathlib import Path

from gesturefsm.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_check_takes_folders_and_reports_every_file(capsys):
    assert main(["check", str(ROOT / "behaviours"), str(ROOT / "scenes"), str(ROOT / "gestures"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    kinds = {Path(p).name: k for p, k in out["files"].items()}
    assert kinds["thesis.yaml"] in ("behaviour", "gestures") and kinds["pick_place.yaml"] == "scene"
    assert out["problems"] == []


def test_check_reports_every_problem_then_exits_2(tmp_path, capsys):
    bad_a = tmp_path / "a.yaml"
    bad_a.write_text("version: 1\nstatic:\n  - {name: grab, closed: [thumb, wrist]}\n")
    missing = tmp_path / "missing.yaml"
    good = ROOT / "scenes" / "drawer.yaml"
    assert main(["check", str(bad_a), str(missing), str(good)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 2
    assert err[0].startswith(f"{bad_a}:3: ") and err[1] == f"{missing}: no such file or folder"
    assert f"{good}: ok (scene)" in captured.out  # the good file is still checked


def test_check_accepts_the_dashboards_saved_settings(tmp_path, capsys):
    from gesturefsm.machine.behaviour import load_behaviour
    from gesturefsm.machine.engine import Engine
    from gesturefsm.robot.scene import load_scene
    from gesturefsm.machine.settings import save_settings

    scene = load_scene(ROOT / "scenes" / "all_tasks.yaml")
    engine = Engine(load_behaviour(ROOT / "behaviours" / "thesis.yaml", scene), scene)
    try:
        gestures, mapping = save_settings(engine, tmp_path)
    finally:
        engine.close()
    assert main(["check", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"{mapping}: ok (mapping)" in out and f"{gestures}: ok (gestures)" in out


def test_label_maps_are_a_kind_check_knows(capsys):
    assert main(["check", str(ROOT / "examples" / "labels" / "mmhgr.yaml")]) == 0
    assert "ok (label map)" in capsys.readouterr().out


def test_an_unknown_key_is_reported_at_its_own_line_with_the_closest_key(tmp_path, capsys):
    text = (ROOT / "examples" / "pick_place.yaml").read_text().replace("time_limit:", "time_limt:")
    f = tmp_path / "pick_place.yaml"
    f.write_text(text.replace("../", str(ROOT) + "/"))
    line = next(i for i, x in enumerate(text.splitlines(), 1) if x.startswith("time_limt:"))
    assert line > 3
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{f}:{line}: scenario: unknown field 'time_limt'; did you mean 'time_limit'?")


# -- every problem, each at its own line -------------------------------------------------

THREE_MISTAKES = """version: 1
description: three mistakes
initial: idle
states: [idle, moving, lost]
transitions:
  - {trigger: grabb, source: idle, dest: moving}
  - {trigger: open_hand, source: movin, dest: idle}
  - {trigger: point, source: idle, dest: idle, actions: [nosuch]}
"""


def test_check_reports_every_problem_of_a_behaviour_at_its_own_line(tmp_path, capsys):
    f = tmp_path / "b.yaml"
    f.write_text(THREE_MISTAKES)
    assert main(["check", str(f), "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert [p.split(": ", 2)[:2] for p in out["problems"]] == [  # in the order they were found
        [f"{f}:6", "transition 'grabb.onset'"],
        [f"{f}:7", "transition 'open_hand.onset'"],
        [f"{f}:8", "transition 'point.onset'"],
        [f"{f}:4", "state 'lost' is never reached"],
    ]
    assert "unknown gesture 'grabb'; did you mean 'grab'?" in out["problems"][0]
    assert "source 'movin' is not a state; did you mean 'moving'?" in out["problems"][1]
    assert "unknown action 'nosuch'" in out["problems"][2]


def test_a_copied_behaviours_missing_files_are_reported_at_their_own_lines(tmp_path, capsys):
    text = (ROOT / "behaviours" / "thesis.yaml").read_text()
    (tmp_path / "mine.yaml").write_text(
        text.replace("../gestures/thesis.yaml", "gone/g.yaml").replace("../scenes/all_tasks.yaml", "gone/s.yaml")
    )
    assert main(["check", str(tmp_path / "mine.yaml")]) == 2
    lines = {i + 1: line for i, line in enumerate(text.splitlines())}
    g = next(n for n, line in lines.items() if line.startswith("gestures:"))
    s = next(n for n, line in lines.items() if line.startswith("scene:"))
    assert capsys.readouterr().err.splitlines() == [
        f"{tmp_path}/mine.yaml:{g}: gestures: no such file '{tmp_path}/gone/g.yaml' (nor a shipped gestures: thesis)",
        f"{tmp_path}/mine.yaml:{s}: scene: no such file '{tmp_path}/gone/s.yaml' (nor a shipped scene: all_tasks, "
        "button, drawer, pick_place)",
    ]


def test_check_reports_every_problem_of_a_scenario_at_its_own_line(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text(
        "version: 1\nscene: pick_place\nbehaviour: thesis\noperator:\n  script:\n    - {reach: box_a}\n"
        "    - {pose: open_hnd}\n    - {reach: nowhere}\ncriteria:\n  - {box_in_goal: box_z}\n  - no_colision\n"
    )
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert [line.split(": ", 1)[0] for line in err] == [f"{f}:7", f"{f}:8", f"{f}:10", f"{f}:11"]
    from gesturefsm.hand.synthetic import POSE_NAMES

    # the poses the simulated operator can show, whatever they are: every one named
    assert err[0].endswith(f"unknown pose 'open_hnd' (known: {', '.join(POSE_NAMES)})") and "open_hand" in POSE_NAMES
    assert "did you mean 'no_collision'?" in err[3]


def test_a_transition_that_does_nothing_is_a_warning_not_a_failure(tmp_path, capsys):
    f = tmp_path / "b.yaml"
    f.write_text(
        "version: 1\ninitial: idle\nstates: [idle, moving]\ntransitions:\n"
        "  - {trigger: grab, source: idle, dest: moving}\n  - {trigger: point, source: moving}\n"
    )
    assert main(["check", str(f), "--json"]) == 0
    captured = capsys.readouterr()
    warning = f"{f}:6: warning: transition 'point.onset' does nothing: no dest and no actions"
    assert captured.err.splitlines() == [warning, f"{f}: ok (behaviour)"]  # --json: the human text to stderr
    assert json.loads(captured.out)["warnings"] == [warning]


def test_an_operator_step_that_would_never_end_is_refused_at_its_line(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text(
        "version: 1\nscene: pick_place\nbehaviour: thesis\noperator:\n  script:\n    - {wait: 1e12}\n"
        "    - {pose: grab, until: held, patience: 1e6}\ncriteria:\n  - no_collision\n"
    )
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0] == f"{f}:6: wait needs seconds in [0, 600], got 1000000000000.0"
    assert err[1] == f"{f}:7: pose.patience must be a number in [0, 600], got 1000000.0"


def test_a_robot_file_open_to_strangers_is_a_warning_at_its_line(tmp_path, capsys):
    f = tmp_path / "open.yaml"
    f.write_text("endpoint: tcp/127.0.0.1:7447\nlisten: [tcp/0.0.0.0:7448]\n")
    assert main(["check", str(f)]) == 0  # valid, but likely a mistake
    assert capsys.readouterr().err.strip() == (
        f"{f}:2: warning: listen: tcp/0.0.0.0:7448 is beyond loopback with no security: whoever reaches it "
        "may command the arm (add security: user and password, or tls)"
    )


def test_a_scene_whose_boxes_cannot_be_as_written_warns_at_their_lines(tmp_path, capsys):
    f = tmp_path / "sc.yaml"
    f.write_text(
        "version: 1\nboxes:\n  - {name: a, position: [0.55, -0.2, 0.025]}\n  - {name: b, position: [0.56, -0.2, 0.03]}\n"
        "  - {name: c, position: [0.55, 0.2, -0.3]}\n  - {name: d, position: [3.0, 0.0, 0.025]}\n"
    )
    assert main(["check", str(f)]) == 0  # valid, but not a scene anyone meant
    assert capsys.readouterr().err.strip().splitlines() == [
        f"{f}:4: warning: box b overlaps box a",
        f"{f}:5: warning: box c reaches 0.325 m into the table (its bottom at z -0.325, the top at 0.000)",
        f"{f}:6: warning: box d is 3.00 m from the base, beyond the arm's reach of 1.00 m",
    ]
    assert main(["check", "scenes"]) == 0 and "warning" not in capsys.readouterr().err  # the shipped ones: none
