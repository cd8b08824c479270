"""The native format round-trips exactly; datasets mix native and leapjs files."""

import json
import shutil
import time

import numpy as np

from gesturefsm.cli import main
from gesturefsm.hand.dataset import parse_name, scan
from gesturefsm.hand.recording import ReplaySource, load_any, load_recording, save_recording
from gesturefsm.hand.synthetic import SyntheticHand, Variability


def test_round_trip_is_exact(tmp_path):
    frames = list(
        SyntheticHand([{"pose": "grab", "hold": 0.5}, {"hide": 0.1}, {"gesture": "swipe_left"}], Variability(seed=4))
    )
    path = save_recording(tmp_path / "u" / "grab-1.npz", frames, user="u", label="grab", rate_hz=100.0)
    back, header = load_recording(path)
    assert header["format"] == "gesturefsm-recording" and header["version"] == 1 and header["user"] == "u"
    assert len(back) == len(frames)
    for a, b in zip(frames, back):
        assert (a.timestamp, a.id, a.label, a.independent) == (b.timestamp, b.id, b.label, b.independent)
        assert len(a.hands) == len(b.hands)
        for ha, hb in zip(a.hands, b.hands):
            assert (ha.id, ha.side, ha.confidence) == (hb.id, hb.side, hb.confidence)
            for name in ("palm_position", "palm_normal", "palm_direction", "palm_velocity", "wrist", "elbow", "joints"):
                np.testing.assert_array_equal(getattr(ha, name), getattr(hb, name))


def test_leapjs_converted_to_native_keeps_every_value(tmp_path, data_dir):
    src = data_dir / "mmhgr" / "user_02" / "ok.json"
    frames, header = load_any(src)
    save_recording(tmp_path / "ok.npz", frames, static=True)
    back, _ = load_any(tmp_path / "ok.npz")
    assert [f.independent for f in back] == [True] * len(frames)
    for a, b in zip(frames, back):
        for ha, hb in zip(a.hands, b.hands):
            np.testing.assert_array_equal(ha.joints, hb.joints)  # NaN carp joints included


def test_dataset_names_and_mixed_formats(tmp_path, data_dir):
    assert parse_name("swipe_left#palm_up-3") == ("swipe_left", "palm_up", "3")
    assert parse_name("open_hand_down-2") == ("open_hand_down", None, "2")
    assert parse_name("fist_moved") == ("fist_moved", None, None)
    (tmp_path / "03").mkdir()
    shutil.copy(data_dir / "guinevere" / "03" / "tap-1.json", tmp_path / "03" / "tap-1.json")
    assert (
        main(
            [
                "record",
                "--out",
                str(tmp_path),
                "--user",
                "synth",
                "--reps",
                "1",
                "--script",
                str(_script(tmp_path)),
                "--label",
                "tap",
            ]
        )
        == 0
    )
    files = scan(tmp_path)
    assert [(f.user, f.label, f.path.suffix) for f in files] == [("03", "tap", ".json"), ("synth", "tap", ".npz")]


def _script(tmp_path):
    path = tmp_path / "tap.yaml"
    path.write_text("- {pose: point, hold: 0.3}\n- {gesture: touch}\n")
    return path


def test_replay_realtime_paces_frames(tmp_path):
    frames = list(SyntheticHand([{"pose": "grab", "hold": 0.3}], Variability.perfect()))
    path = save_recording(tmp_path / "g.npz", frames, rate_hz=100.0)
    t0 = time.perf_counter()
    n = sum(1 for _ in ReplaySource(path, realtime=True))
    wall = time.perf_counter() - t0
    sim = frames[-1].timestamp - frames[0].timestamp
    assert n == len(frames) and wall >= sim * 0.9


def test_record_without_script_writes_every_gesture(tmp_path, capsys):
    assert main(["record", "--out", str(tmp_path), "--reps", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    files = scan(tmp_path)
    assert out["written"] == len(files) == 25
    labels = {f.label for f in files}
    assert {"grab", "pinch", "italian", "thumbs_up", "swipe_forward", "circle_ccw", "pin"} <= labels


def test_frame_clock_hands_out_each_frame_once_by_time():
    from gesturefsm.hand.recording import FrameClock

    frames = list(SyntheticHand([{"pose": "grab", "hold": 0.5}], Variability.perfect()))
    clock = FrameClock(frames)
    first = clock(0.1)
    assert 9 <= len(first) <= 12 and not clock.done
    rest = clock(10.0)
    assert first + rest == frames and clock.done and clock(11.0) == []
