"""The shipped files: found inside the package, run by name, listed with what each does."""

import json
from pathlib import Path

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
    assert capsys.readouterr().err == "sub/bad.yaml:5: scenario.scene: no such file 'nope.yaml'\n"


def test_check_accepts_every_shipped_file(capsys):
    """All but the learned-pin example, whose model is trained first (its header says how)."""
    assert main(["check", *[str(shipped.folder() / name) for name in shipped.FOLDERS]]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"{shipped.folder()}/examples/button_learned_pin.yaml:11: scenario.recognizer.dynamic: "
        f"no such file '{shipped.folder()}/models/dynamic_synthetic'"
    ]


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
