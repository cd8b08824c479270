"""``gesturefsm init DIR``: a project folder of one's own that checks and runs as it is."""

import json
import os

import pytest

from gesturefsm import shipped
from gesturefsm.cli import main


def test_init_writes_editable_copies_that_point_at_each_other(tmp_path, capsys):
    mine = tmp_path / "mine"
    assert main(["init", str(mine), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in mine.iterdir()) == [
        "README.md",
        "behaviour.yaml",
        "gestures.yaml",
        "pick_place.yaml",
        "scene.yaml",
    ]
    assert out["scenario"] == str(mine / "pick_place.yaml") and out["example"] == "pick_place"
    scenario = (mine / "pick_place.yaml").read_text()
    assert "\nscene: scene.yaml\n" in scenario and "\nbehaviour: behaviour.yaml\n" in scenario
    behaviour = (mine / "behaviour.yaml").read_text()
    assert "\ngestures: gestures.yaml\n" in behaviour
    assert "\nscene: scene.yaml   # for checking names; a scenario brings its own scene\n" in behaviour
    assert (mine / "scene.yaml").read_text() == (shipped.folder() / "scenes" / "pick_place.yaml").read_text()
    assert "gesturefsm run " + str(mine / "pick_place.yaml") in (mine / "README.md").read_text()


def test_the_new_folder_checks_clean_and_its_scenario_passes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "mine"]) == 0
    assert capsys.readouterr().out.splitlines()[-2:] == [
        "  gesturefsm check mine",
        "  gesturefsm run mine/pick_place.yaml",
    ]
    assert main(["check", "mine"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "mine/behaviour.yaml: ok (behaviour)",
        "mine/gestures.yaml: ok (gestures)",
        "mine/pick_place.yaml: ok (scenario)",
        "mine/scene.yaml: ok (scene)",
    ]
    assert main(["run", "mine/pick_place.yaml", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["success"] is True


def test_an_edit_to_the_copied_scene_is_what_the_run_reads(tmp_path, capsys):
    assert main(["init", str(tmp_path / "m")]) == 0
    scene = tmp_path / "m" / "scene.yaml"
    scene.write_text(scene.read_text().replace("box_a", "crate", 1))
    assert main(["check", str(tmp_path / "m" / "pick_place.yaml")]) == 2
    assert "box_a" in capsys.readouterr().err  # the scenario still names the old box: the copy is read


@pytest.mark.slow
@pytest.mark.parametrize("example", ["button", "button_learned_pin", "drawer"])
def test_init_starts_from_any_shipped_example(example, tmp_path, capsys):
    assert main(["init", str(tmp_path / "p"), "--from", example]) == 0
    assert main(["check", str(tmp_path / "p")]) == 0
    capsys.readouterr()
    assert main(["run", str(tmp_path / "p" / f"{example}.yaml"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["success"] is True


def test_a_trained_model_stays_the_shipped_one_by_name(tmp_path):
    assert main(["init", str(tmp_path / "p"), "--from", "button_learned_pin"]) == 0
    assert "\nrecognizer: {dynamic: dynamic_synthetic}\n" in (tmp_path / "p" / "button_learned_pin.yaml").read_text()


def test_init_refuses_a_folder_that_holds_anything(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["init", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (
        f"{tmp_path}: is not empty; give an empty or new folder, or --force to write into it\n"
    )
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]
    assert main(["init", str(tmp_path), "--force"]) == 0
    assert (tmp_path / "notes.txt").read_text() == "mine" and (tmp_path / "pick_place.yaml").is_file()


def test_init_from_an_unknown_example_names_the_shipped_ones(tmp_path, capsys):
    assert main(["init", str(tmp_path / "p"), "--from", "drawr"]) == 2
    assert capsys.readouterr().err == (
        "drawr: no such scenario file or shipped example; did you mean 'drawer'? (shipped: button, "
        "button_learned_pin, drawer, pick_place; gesturefsm examples describes them)\n"
    )
    assert not (tmp_path / "p").exists()


def test_init_on_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["init", str(tmp_path / "f")]) == 2
    assert capsys.readouterr().err == f"{tmp_path}/f: is a file; a project is a folder\n"


def test_force_keeps_the_users_own_files_and_says_where(tmp_path, capsys):
    (tmp_path / "README.md").write_text("my notes\n")
    assert main(["init", str(tmp_path), "--force"]) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path}/README.md (yours kept as {tmp_path}/README.md.bak)" in out.splitlines()
    assert (tmp_path / "README.md.bak").read_text() == "my notes\n"
    assert main(["init", str(tmp_path), "--force"]) == 0  # its own files again: nothing to keep
    assert "kept" not in capsys.readouterr().out and not (tmp_path / "README.md.bak.2").exists()


@pytest.mark.parametrize(
    "make, message",
    [
        (
            lambda p, outside: p.symlink_to(outside),
            "is a link; init writes no file through a link (remove it, or init another folder)",
        ),
        (
            lambda p, outside: p.mkdir(),
            "is a folder; init writes a file of this name (move it, or init another folder)",
        ),
        (
            lambda p, outside: os.mkfifo(p),
            "is not a regular file; init writes a file of this name (move it, or init another folder)",
        ),
    ],
    ids=["link out of the folder", "a folder", "a FIFO"],
)
def test_force_never_writes_through_a_link_into_a_folder_or_a_fifo_and_never_half(tmp_path, capsys, make, message):
    mine, outside = tmp_path / "mine", tmp_path / "outside.md"
    mine.mkdir()
    outside.write_text("not the project's\n")
    make(mine / "README.md", outside)
    assert main(["init", str(mine), "--force"]) == 2
    assert capsys.readouterr().err == f"{mine}/README.md: {message}\n"
    assert outside.read_text() == "not the project's\n"
    assert sorted(p.name for p in mine.iterdir()) == ["README.md"]  # nothing else was written
