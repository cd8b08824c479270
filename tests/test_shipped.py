"""The shipped files: found inside the package, run by name, listed with what each does."""

import json
from pathlib import Path

import pytest

from gesturefsm import shipped
from gesturefsm.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_the_shipped_files_live_in_the_package_and_the_clone_links_to_them():
    assert shipped.folder() == ROOT / "gesturefsm" / "shipped"
    for name in shipped.FOLDERS:
        assert (ROOT / name).resolve() == shipped.folder() / name
    assert shipped.path("gestures/thesis.yaml").is_file()


def test_examples_lists_every_shipped_scenario_with_its_description(capsys):
    assert main(["examples"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split(None, 1) == ["button", "click the middle button once"]
    assert any(
        line.startswith("pick_place ") and line.endswith("pick box_a and place it in its goal region") for line in lines
    )
    assert lines[-1] == f"(in {shipped.folder() / 'examples'}; run one: gesturefsm run NAME)"


def test_examples_json_is_one_object_naming_each_file(capsys):
    assert main(["examples", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    by_name = {e["name"]: e for e in out["examples"]}
    assert Path(by_name["drawer"]["path"]) == shipped.folder() / "examples" / "drawer.yaml"
    assert all(e["description"] for e in out["examples"])


def test_run_by_a_misspelt_name_suggests_the_shipped_one(capsys):
    assert main(["run", "pick_plce"]) == 2
    assert capsys.readouterr().err == (
        "pick_plce: no such scenario file or shipped example; did you mean "
        "'pick_place'? (shipped: button, button_learned_pin, drawer, pick_place; "
        "gesturefsm examples describes them)\n"
    )


def test_a_path_is_never_taken_for_a_name(capsys):
    assert main(["run", "nothere/pick_place.yaml"]) == 2
    assert capsys.readouterr().err == "nothere/pick_place.yaml: no such scenario file\n"


def test_a_scenario_reads_dotdot_as_the_shell_does(tmp_path, monkeypatch, capsys):
    """examples/ is a link into the package: ../models beside it is the clone's models/ (where its
    header trains one), not a folder inside the package."""
    text = (ROOT / "examples" / "pick_place.yaml").read_text().replace("../scenes/pick_place.yaml", "../nope.yaml")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "bad.yaml").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "sub/bad.yaml"]) == 2
    assert capsys.readouterr().err == (
        "sub/bad.yaml:5: scenario.scene: no such file 'nope.yaml' (nor a shipped scene: all_tasks, button, "
        "drawer, pick_place)\n"
    )


def test_check_accepts_every_shipped_file(capsys):
    """The learned-pin example too: its model ships (models/dynamic_synthetic)."""
    assert main(["check", *[str(shipped.folder() / name) for name in shipped.LAYOUT]]) == 0
    out = capsys.readouterr().out
    assert f"{shipped.folder()}/examples/button_learned_pin.yaml: ok (scenario)" in out
    assert f"{shipped.folder()}/models/dynamic_synthetic: ok (dynamic model)" in out


MINE = """version: 1
description: open the drawer, from a folder of one's own
scene: drawer
behaviour: thesis
operator:
  script:
    - {reach: drawer}
criteria:
  - no_collision
"""


def test_a_scenario_anywhere_names_the_shipped_files(tmp_path, monkeypatch, capsys):
    (tmp_path / "s.yaml").write_text(MINE)
    monkeypatch.chdir("/")
    assert main(["check", str(tmp_path / "s.yaml")]) == 0
    assert capsys.readouterr().out == f"{tmp_path}/s.yaml: ok (scenario)\n"


def test_a_copied_shipped_scenario_keeps_its_dotdot_references(tmp_path, capsys):
    (tmp_path / "copy.yaml").write_text((shipped.folder() / "examples" / "pick_place.yaml").read_text())
    assert main(["check", str(tmp_path / "copy.yaml")]) == 0
    from gesturefsm.scenario.spec import load_scenario

    sc = load_scenario(tmp_path / "copy.yaml")
    assert sc.scene.path == str(shipped.folder() / "scenes" / "pick_place.yaml")


def test_a_file_of_ones_own_comes_before_the_shipped_name(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(MINE)
    (tmp_path / "drawer").write_text("not a scene: [\n")  # `scene: drawer` is this file now
    assert main(["check", str(tmp_path / "s.yaml")]) == 2
    assert capsys.readouterr().err.startswith(f"{tmp_path}/drawer:")


def test_a_misspelt_shipped_name_in_yaml_says_which_names_there_are(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(MINE.replace("scene: drawer", "scene: drawr"))
    assert main(["check", str(tmp_path / "s.yaml")]) == 2
    assert capsys.readouterr().err == (
        f"{tmp_path}/s.yaml:3: scenario.scene: no such file '{tmp_path}/drawr'; did you mean 'drawer'? "
        "(nor a shipped scene: all_tasks, button, drawer, pick_place)\n"
    )


def test_check_takes_the_names_run_takes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["check", "pick_place", "thesis", "examples"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{shipped.folder()}/examples/pick_place.yaml: ok (scenario)"
    assert out[1] == f"{shipped.folder()}/behaviours/thesis.yaml: ok (behaviour)"
    assert f"{shipped.folder()}/examples/button.yaml: ok (scenario)" in out


@pytest.mark.slow
def test_every_listed_example_runs_by_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for e in shipped.examples():
        assert main(["run", e.name, "--json"]) == 0, e.name
        assert json.loads(capsys.readouterr().out)["success"] is True, e.name
    assert list(tmp_path.iterdir()) == []  # nothing trained or written on the way


def test_check_knows_a_ros2_robot_configuration(capsys):
    assert main(["check", str(ROOT / "robots" / "lbr.yaml")]) == 0
    assert capsys.readouterr().out.endswith("lbr.yaml: ok (ros2 robot)\n")


def test_the_readmes_shipped_paths_work_from_any_directory(tmp_path, monkeypatch):
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.recognize.rules.gestureset import load_gestures

    monkeypatch.chdir(tmp_path)
    assert load_label_map("examples/labels/mmhgr.yaml")["index"] == "point"
    assert "grab" in load_gestures("gestures/thesis.yaml").names
    assert shipped.resolve("examples/labels/nope.yaml") == Path("examples/labels/nope.yaml")  # its loader says
    (tmp_path / "examples" / "labels").mkdir(parents=True)
    (tmp_path / "examples" / "labels" / "mmhgr.yaml").write_text("index: none\n")
    assert load_label_map("examples/labels/mmhgr.yaml")["index"] == "none"  # a file of one's own comes first


def test_an_unknown_name_with_nothing_close_has_no_stray_semicolon(capsys):
    assert main(["run", "nope"]) == 2
    assert capsys.readouterr().err == (
        "nope: no such scenario file or shipped example (shipped: button, button_learned_pin, drawer, "
        "pick_place; gesturefsm examples describes them)\n"
    )
