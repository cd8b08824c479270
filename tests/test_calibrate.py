"""Per-person calibration: a gesture file tuned to one person's recorded poses."""

import json
import shutil

import numpy as np
import pytest

from pathlib import Path

from gesturefsm.cli import main
from gesturefsm.learn.calibrate import calibrate, choose_thresholds, predict, scores
from gesturefsm.recognize.rules.gestureset import load_gestures
from gesturefsm.recognize.rules.thresholds import Threshold

ROOT = Path(__file__).resolve().parents[1]


def test_calibrate_writes_a_checked_gesture_file_for_one_person(tmp_path, capsys, data_dir):
    person = tmp_path / "recordings" / "user_15"  # one person's folder, as the record page writes it
    shutil.copytree(data_dir / "mmhgr" / "user_15", person)
    out = tmp_path / "user_15.yaml"
    args = ["calibrate", "--data", str(person), "--labels", "examples/labels/mmhgr.yaml", "--out", str(out)]
    assert main([*args, "--guard-seeds", "1", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["person"] == "user_15" and rep["frames"]["grab"] == 12 and rep["frames"]["none"] == 120
    assert rep["accuracy_after"] >= rep["accuracy_before"]
    assert main(["check", str(out)]) == 0
    shipped, mine = load_gestures().raw, load_gestures(str(out)).raw
    for th in Threshold.every(shipped):  # every threshold within the reach of the shipped one
        assert abs(th.get(mine) - th.get(shipped)) <= 0.16 + 1e-9
    assert out.read_text().startswith("# calibrated by `gesturefsm calibrate`")


def test_calibrating_on_a_dataset_of_many_people_asks_for_one(tmp_path, capsys, data_dir):
    args = ["calibrate", "--data", str(data_dir / "mmhgr"), "--labels", "examples/labels/mmhgr.yaml"]
    assert main([*args, "--out", str(tmp_path / "x.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(
        "calibration is for one person; this holds 18 (user_01, user_02, user_03, user_04, "
        "user_05, user_06, user_07, user_08, user_09, user_10, user_11, user_12, user_13, user_14, "
        "user_15, user_16, user_17, user_18): pick one with --users"
    )
    assert err.startswith(str(data_dir / "mmhgr") + ":")
    assert not (tmp_path / "x.yaml").exists()


def test_calibrate_refuses_a_bad_out_or_reach_before_any_work(tmp_path, capsys, data_dir):
    args = ["calibrate", "--data", str(data_dir / "mmhgr" / "user_15"), "--labels", "examples/labels/mmhgr.yaml"]
    assert main([*args, "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == f"--out: {tmp_path} is a folder; give a file name\n"
    for bad in ("0", "-0.1", "nan"):
        with pytest.raises(SystemExit) as e:
            main([*args, "--out", str(tmp_path / "x.yaml"), "--reach", bad])
        assert e.value.code == 2
        assert capsys.readouterr().err.endswith(f"argument --reach: must be a finite number > 0, got {bad}\n")


def test_a_label_map_is_blamed_at_its_own_line(tmp_path, capsys, data_dir):
    person = ["calibrate", "--data", str(data_dir / "mmhgr" / "user_15"), "--out", str(tmp_path / "x.yaml")]
    text = (ROOT / "examples" / "labels" / "mmhgr.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("index: point", "index: pointy"))
    line = bad.read_text().splitlines().index("index: pointy") + 1
    assert main([*person, "--labels", str(bad)]) == 2
    assert capsys.readouterr().err.startswith(
        f"{bad}:{line}: label 'index' maps to 'pointy', which is not a gesture of the gesture file (gestures: "
    )
    bad.write_text(text + "wave_hello: grab\n")  # a label this person's recordings lack: said, then ignored
    assert main([*person, "--labels", str(bad), "--guard-seeds", "0"]) == 0
    assert f"{bad}:{len(text.splitlines()) + 1}: label map names 'wave_hello', which no recording" in (
        capsys.readouterr().err
    )
    bad.write_text("".join(f"{ln.split(':')[0]}: none\n" for ln in text.splitlines() if ": " in ln))
    assert main([*person, "--labels", str(bad)]) == 2
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith(
            "user_15: no frames of open_hand nor grab: nothing to calibrate the hand's opening on "
            "(map the poses that show them with --labels)"
        )
    )


def test_a_threshold_moves_only_for_a_gain_of_more_than_one_frame():
    raw = load_gestures().raw  # open.index.on 0.8: an index opened to 0.7 is closed, the hand a fist
    x, truth = _frames_where_index_opens_at(0.7, n=1)
    assert predict(raw, x).tolist() == ["grab"]
    assert calibrate(raw, x, truth).changes == {}  # one frame could be noise
    x, truth = _frames_where_index_opens_at(0.7, n=3)
    mine = calibrate(raw, x, truth)
    assert mine.changes["open.index.on"][1] <= 0.7 and predict(mine.raw, x).tolist() == ["point"] * 3


def test_a_search_with_no_reach_limit_may_go_further_than_a_calibration():
    raw = load_gestures().raw
    x, truth = _frames_where_index_opens_at(0.5)
    free = choose_thresholds(raw, x, truth)
    near = calibrate(raw, x, truth, reach=0.05)
    assert (predict(free.raw, x) == truth).mean() >= (predict(near.raw, x) == truth).mean()
    assert all(abs(b - a) <= 0.05 + 1e-9 for a, b in near.changes.values())


def test_scores_count_false_fires_on_frames_that_should_select_nothing():
    s = scores(np.array(["grab", "none", "none", "grab"]), np.array(["none", "none", "none", "grab"]))
    assert s["accuracy"] == 0.75 and s["false_grab"] == pytest.approx(1 / 3) and s["recall_grab"] == 1.0


def _frames_where_index_opens_at(level, n=20):
    """Frames of a pointing person whose index opens only to ``level``: point for the rules only
    if the index's threshold comes down."""
    from gesturefsm.hand.features import FEATURE_INDEX, I_CONF

    x = np.full((n, len(FEATURE_INDEX)), np.nan)
    x[:, I_CONF] = 1.0
    for f in ("thumb", "middle", "ring", "pinky"):
        x[:, FEATURE_INDEX[f"oc.{f}"]] = 0.1
    x[:, FEATURE_INDEX["oc.index"]] = level
    return x, np.array(["point"] * n)


def test_a_study_runs_with_a_persons_gesture_file_and_refuses_one_with_other_gestures(tmp_path, capsys, data_dir):
    import yaml

    hands = ["--hands", str(data_dir / "mmhgr" / "user_15"), "--hands-labels", "examples/labels/mmhgr_hands.yaml"]
    mine = tmp_path / "user_15.yaml"
    raw = load_gestures().raw
    raw["latches"]["open"]["middle"] = {"on": 0.9, "off": 0.7}  # as user_15's calibration chose
    mine.write_text(yaml.safe_dump(raw, sort_keys=False))
    args = ["study", "pick_place", "--operators", "1", "--workers", "1", *hands, "--json"]
    assert main([*args, "--gestures", str(mine)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["per_hands"]["user_15"]["runs"] == 1
    assert out["gesture_files"] == [str(mine)] and out["per_hands"]["user_15"]["gesture_file"] == str(mine)
    raw["static"] = [g for g in raw["static"] if g["name"] != "pinch"]
    mine.write_text(yaml.safe_dump(raw, sort_keys=False))
    assert main([*args, "--gestures", str(mine)]) == 2
    err = capsys.readouterr().err.strip()
    shipped = ROOT / "gesturefsm" / "shipped" / "gestures" / "thesis.yaml"
    assert err == f"{mine}: the gestures differ from the behaviour's {shipped} in pinch", err
