"""Bad sensor data and bad files: a clear error or a counted, skipped frame; never a crash."""

import json

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import DataError
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.recording import load_recording, save_recording
from gesturefsm.hand.synthetic import SyntheticHand, Variability


def _frames(n=30, seed=0):
    return list(SyntheticHand([{"pose": "point", "hold": n / 100}], Variability.perfect(seed)))[:n]


def _with_hand(frame, **changes):
    from dataclasses import replace

    return Frame(frame.timestamp, (replace(frame.hands[0], **changes),), frame.id)


def test_nan_and_inf_hands_are_dropped_and_counted():
    frames = _frames()
    bad = frames[5].hands[0]
    frames[5] = _with_hand(frames[5], palm_position=np.array([np.nan, 0.2, 0.0]))
    frames[6] = _with_hand(frames[6], joints=np.where(np.ones((5, 5, 3), bool), np.inf, bad.joints))
    pipe = HandPipeline()
    steps = list(pipe.run(frames))
    assert len(steps) == len(frames)  # the frames stay, their bad hands go
    assert steps[5].processed == {} and steps[6].processed == {}
    assert pipe.stats()["skipped"] == {"bad_hand": 2}
    assert all(np.isfinite(s.processed["right"].values).sum() > 200 for s in steps if s.processed)


def test_missing_fingers_are_a_counted_bad_hand():
    frames = _frames()
    joints = frames[3].hands[0].joints.copy()
    joints[2:, 1:] = np.nan  # middle, ring, pinky not reported
    frames[3] = _with_hand(frames[3], joints=joints)
    pipe = HandPipeline()
    list(pipe.run(frames))
    assert pipe.stats()["skipped"] == {"bad_hand": 1}
    assert "middle, ring, pinky" in pipe.sanitizer.counts.first_reason["bad_hand"]


def test_duplicated_and_backwards_timestamps_skip_the_frame():
    frames = _frames()
    frames[10] = Frame(frames[9].timestamp, frames[10].hands, frames[10].id)
    frames[20] = Frame(frames[19].timestamp - 0.5, frames[20].hands, frames[20].id)
    frames[25] = Frame(float("nan"), frames[25].hands, frames[25].id)
    pipe = HandPipeline()
    steps = list(pipe.run(frames))
    assert len(steps) == len(frames) - 3
    assert pipe.stats()["skipped"] == {"duplicate_timestamp": 1, "backwards_timestamp": 1, "bad_timestamp": 1}
    t = [s.frame.timestamp for s in steps]
    assert all(b > a for a, b in zip(t, t[1:]))


def test_a_hand_id_change_restarts_velocity_instead_of_jumping():
    frames = _frames(40)
    # from frame 20 on, the "same" hand has a new id and sits 30 cm to the right
    for i in range(20, 40):
        h = frames[i].hands[0]
        frames[i] = _with_hand(
            frames[i], id=99, palm_position=h.palm_position + [0.3, 0, 0], joints=h.joints + [0.3, 0, 0]
        )
    pipe = HandPipeline()
    steps = list(pipe.run(frames))
    speeds = [s.processed["right"]["index_speed"] for s in steps]
    assert pipe.stats()["hand_changes"] == 1
    assert max(speeds) < 0.5  # a 30 cm jump in 10 ms would read as 30 m/s


def test_truncated_leapjs_names_file_and_line(tmp_path):
    good = json.dumps({"frames": 1, "data": [{"id": 1, "timestamp": 5, "hands": [], "pointables": []}]}, indent=1)
    path = tmp_path / "cut.json"
    path.write_text(good[: len(good) // 2])
    with pytest.raises(DataError) as e:
        load_leapjs(path)
    assert str(e.value).startswith(f"{path}:")
    assert "not valid JSON (truncated?)" in str(e.value)


def test_non_json_and_wrong_shape_are_clear_errors(tmp_path):
    (tmp_path / "a.json").write_text("PK\x03\x04 this is not json")
    (tmp_path / "b.json").write_text('{"hello": 1}')
    with pytest.raises(DataError, match="not valid JSON"):
        load_leapjs(tmp_path / "a.json")
    with pytest.raises(DataError, match=r"b.json:1: not a leapjs recording"):
        load_leapjs(tmp_path / "b.json")


def test_leapjs_frames_with_odd_content_parse_to_counted_skips(tmp_path):
    frames = [
        {"id": 1, "timestamp": 1000, "hands": [], "pointables": []},  # no hand
        {"id": 2, "timestamp": 2000, "hands": [{"id": 7, "type": "right"}], "pointables": []},  # empty hand
        {"id": 3, "hands": []},  # no timestamp
        "garbage",
    ]
    path = tmp_path / "odd.json"
    path.write_text(json.dumps({"frames": 4, "data": frames}))
    loaded, _ = load_leapjs(path)
    pipe = HandPipeline()
    steps = list(pipe.run(loaded))
    assert len(steps) == 2
    assert pipe.stats()["skipped"] == {"bad_hand": 1, "bad_timestamp": 2}


def test_truncated_or_tampered_native_recording(tmp_path):
    path = save_recording(tmp_path / "r.npz", _frames(), label="point")
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[:500])
    with pytest.raises(DataError, match="cut.npz: not a gesturefsm recording"):
        load_recording(cut)
    z = dict(np.load(path))
    del z["joints"]
    np.savez(tmp_path / "nojoints.npz", **z)
    with pytest.raises(DataError, match="nojoints.npz: field joints is missing"):
        load_recording(tmp_path / "nojoints.npz")
    z = dict(np.load(path))
    z["hand_side"] = np.full_like(z["hand_side"], 5)
    np.savez(tmp_path / "side.npz", **z)
    with pytest.raises(DataError, match="field hand_side must be 0"):
        load_recording(tmp_path / "side.npz")


def test_cli_bad_file_is_exit_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text('{"data": [1,')
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"{path}:1: not valid JSON")
    assert main(["replay", str(tmp_path / "missing.npz")]) == 2
    assert "missing.npz: no such file" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["''", "."])
def test_a_scenario_whose_scene_is_a_folder_is_refused_at_its_line(tmp_path, capsys, value):
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "examples" / "pick_place.yaml").read_text()
    text = text.replace("scene: ../scenes/pick_place.yaml", f"scene: {value}")
    text = text.replace("behaviour: ../", f"behaviour: {root}/")
    f = tmp_path / "s.yaml"
    f.write_text(text)
    assert main(["run", str(f)]) == 2
    assert capsys.readouterr().err.strip() == f"{f}:5: scenario.scene: '{tmp_path}' is a folder, not a file"
