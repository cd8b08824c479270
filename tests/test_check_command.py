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
