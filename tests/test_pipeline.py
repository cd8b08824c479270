"""One pipeline from one spec: sources opened by name from the registry, an unknown name said
with its suggestion at the flag and at the YAML line, a source added by a module of its own,
and the example of docs/concepts/pipeline.md run as written."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError, RegistryError
from gesturefsm.hand.source import SOURCES, SourceBase, SourceSpec, open_source
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.machine.drive import drive
from gesturefsm.pipeline import PipelineSpec, build

ROOT = Path(__file__).resolve().parents[1]
MMHGR = ROOT / ".." / "shared" / "data" / "mmhgr"


class StillHand(SourceBase):
    """A source as a third party would write one: an open hand held still for a second."""

    def __init__(self, seed: int):
        self.hand = SyntheticHand([{"pose": "open_hand", "hold": 1.0}], Variability(seed=seed), "still")
        self.rate_hz = self.hand.rate_hz

    def __iter__(self):
        return iter(self.hand)


def open_still(spec: SourceSpec) -> StillHand:
    """An open hand held still, seeded by ``spec.seed``."""
    return StillHand(spec.seed)


@pytest.fixture
def still():
    """The whole of adding a source: a builder from the spec, registered under its name (and
    forgotten after the test, so other tests see the shipped sources only)."""
    SOURCES.register("still", open_still)
    yield
    SOURCES.unregister("still")


def test_a_source_registered_by_its_own_module_opens_from_the_flag_and_from_code(capsys, still):
    assert main(["replay", "--source", "still", "--seed", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["source"] == "StillHand" and out["frames_out"] > 50 and out["hand_frames"]["right"] > 50
    pipe = build(PipelineSpec(source=SourceSpec("still")))
    try:
        tick = drive(pipe.engine, pipe.frames_until, 1.5, pipe.operator)
    finally:
        pipe.close()
    assert pipe.what == "still" and tick.t == pytest.approx(1.5) and pipe.engine.tops["right"] == "open_hand"


def test_an_unknown_source_at_the_flag_names_the_closest_and_every_known_one(capsys, still):
    assert main(["replay", "--source", "synthetc"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("--source: unknown source 'synthetc'; did you mean 'synthetic'? (known: ")
    assert "still" in err and "webcam" in err


def test_an_unknown_source_in_code_is_a_registry_error_with_its_suggestion():
    with pytest.raises(RegistryError, match=r"^unknown source 'webcm'; did you mean 'webcam'\? \(known: "):
        open_source(SourceSpec("webcm"))
    with pytest.raises(RegistryError, match="did you mean 'replay'"):
        build(PipelineSpec(source=SourceSpec("replya", file="x.npz")))


def camera_scenario(tmp_path: Path, source: str) -> Path:
    """A scenario file whose operator is the camera source ``source`` (YAML after ``source:``)."""
    top = {"version": 1, "scene": str(ROOT / "scenes" / "pick_place.yaml")}
    top["behaviour"] = str(ROOT / "behaviours" / "thesis.yaml")
    text = "".join(f"{k}: {v}\n" for k, v in top.items())
    path = tmp_path / "cam.yaml"
    path.write_text(f"{text}operator:\n  source:{source}\ncriteria: [no_safety_stop]\n")
    return path


def test_an_unknown_camera_kind_in_a_scenario_names_its_line(tmp_path):
    from gesturefsm.scenario.spec import load_scenario

    sc = camera_scenario(tmp_path, "\n    kind: webcm")
    with pytest.raises(ConfigError) as e:
        load_scenario(str(sc))
    assert str(e.value).startswith(f"{sc}:6: ") and "did you mean 'webcam'?" in str(e.value)


def test_a_scenario_camera_source_is_a_source_spec(tmp_path):
    from gesturefsm.scenario.spec import load_scenario

    sc = camera_scenario(tmp_path, " {kind: webcam, index: 3, width: 320, complexity: 0, mirrored: true}")
    spec = load_scenario(str(sc)).operator["source"]
    assert (spec.name, spec.index, spec.width, spec.complexity, spec.reconnect) == ("webcam", 3, 320, 0, True)
    assert spec.camera.mirrored and spec.label == "webcam 3"


@pytest.mark.skipif(not MMHGR.is_dir(), reason="needs ../shared/data")
def test_a_leapjs_recording_drives_the_engine_through_the_pipeline():
    file = next(iter(sorted(MMHGR.glob("*/*.json"))))
    pipe = build(PipelineSpec(source=SourceSpec("leapjs", file=str(file))))
    try:
        drive(pipe.engine, pipe.frames_until, 0.5, pipe.operator)
    finally:
        pipe.close()
    assert pipe.finished() and pipe.what == f"leapjs {file}"


def test_a_bad_recording_is_an_error_naming_it_and_the_spec_builds_nothing(tmp_path):
    bad = tmp_path / "run.json"
    bad.write_text("{not json")
    with pytest.raises(Exception) as e:
        build(PipelineSpec(source=SourceSpec("replay", file=str(bad))))
    assert str(e.value).startswith(f"{bad}:1: not valid JSON")


def test_the_pages_example_of_building_a_pipeline_in_code_runs_as_written(capsys):
    page = (ROOT / "docs" / "concepts" / "pipeline.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", page, re.S | re.M)
    exec(compile(blocks[0], "docs/concepts/pipeline.md", "exec"), {})
    said = capsys.readouterr().out.strip().splitlines()[-1]
    assert said.startswith("synthetic hand: ") and "open_hand" in said


def test_a_trained_model_in_the_spec_takes_the_place_of_the_part_it_gives():
    from gesturefsm import shipped

    from gesturefsm.recognize.dynamic.live import ModelMotions
    from gesturefsm.recognize.rules.deterministic import RuleMotions, RulePoses

    model = str(shipped.path("models/dynamic_synthetic"))
    for models, motions in (([], RuleMotions), ([model], ModelMotions)):
        pipe = build(PipelineSpec(models=models))
        try:
            r = pipe.engine.recognizer
            # a dynamic model spots the dynamic gestures in place of the file's detectors; the poses stay the rules'
            assert r.make_poses is RulePoses
            assert [type(make(r.gestures, "right")) for make in r.make_motions] == [motions]
        finally:
            pipe.close()


def test_a_folder_that_is_no_model_is_refused_before_the_robot_opens(tmp_path):
    (tmp_path / "card.json").write_text('{"format": "gesturefsm-static-model"}')
    with pytest.raises(ConfigError) as e:
        build(PipelineSpec(models=[str(tmp_path)]))
    assert str(e.value) == f"{tmp_path}: not a model folder: needs card.json and weights.safetensors"
