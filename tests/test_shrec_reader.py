"""SHREC'17 / DHG skeleton folders read as a dataset: the shared train split, bad files named by line."""

import json
import shutil

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand import shrec
from gesturefsm.hand.dataset import scan
from gesturefsm.hand.recording import load_any

ONE = "gesture_9/finger_2/subject_3/essai_1/skeletons_world.txt"  # swipe up, whole hand


def test_the_shared_train_split_is_20_subjects_and_1960_sequences(data_dir):
    files = scan(data_dir / "shrec17")
    assert len(files) == 1960 and len({f.user for f in files}) == 20
    assert len({f.label for f in files}) == 14 and {"grab", "swipe_v", "shake"} <= {f.label for f in files}
    f28 = scan(data_dir / "shrec17", classes=28)
    assert len({f.label for f in f28}) == 28 and "swipe_up_hand" in {f.label for f in f28}
    first = files[0]
    assert (first.user, first.label, first.variant, first.rep) == ("subject_2", "grab", "finger_1", "1")


def test_a_sequence_maps_into_our_frame_in_metres_and_sensor_axes(data_dir):
    frames, header = load_any(data_dir / "shrec17" / ONE)
    assert header["rate_hz"] == 30.0 and len(frames) == 57
    assert frames[1].timestamp == pytest.approx(1 / 30)
    hands = [f.hands[0] for f in frames]
    assert all(h.side == "right" and not h.problems() for h in hands)
    h = hands[0]
    assert np.isnan(h.joints[1:, 0]).all()  # no metacarpal bases but the thumb's ...
    np.testing.assert_array_equal(h.joints[0, 0], h.joints[0, 1])  # ... of zero length, as the Leap's
    assert 0.05 < np.linalg.norm(h.joints[2, 1] - h.wrist) < 0.12  # wrist to middle knuckle, metres
    assert h.palm_normal[2] < -0.8  # the palm faces the camera (-z)
    assert h.palm_direction[1] > 0.8  # fingers up
    palm_y = np.array([x.palm_position[1] for x in hands])
    assert palm_y[-1] - palm_y[0] > 0.05  # a swipe up goes up (+y)


def test_replay_and_features_run_on_a_skeleton_file(data_dir, capsys):
    assert main(["replay", str(data_dir / "shrec17" / ONE), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["frames_out"] == 57 and out["hand_frames"]["right"] == 57 and out["skipped"] == {}


def _copy_one(data_dir, tmp_path, listing_text):
    root = tmp_path / "shrec"
    dest = root / ONE
    dest.parent.mkdir(parents=True)
    shutil.copy(data_dir / "shrec17" / ONE, dest)
    (root / "train_gestures.txt").write_text(listing_text)
    return root


def test_a_listing_naming_a_missing_file_is_refused_with_its_line(data_dir, tmp_path, capsys):
    root = _copy_one(data_dir, tmp_path, "9 2 3 1 9 18 57\n9 2 3 2 9 18 60\n")
    with pytest.raises(DataError) as e:
        scan(root)
    assert str(e.value) == (
        f"{root / 'train_gestures.txt'}:2: names "
        "gesture_9/finger_2/subject_3/essai_2/skeletons_world.txt, which does not exist"
    )
    assert main(["train", "dynamic", "--data", str(root), "--out", str(tmp_path / "m")]) == 2
    assert f"{root / 'train_gestures.txt'}:2: names" in capsys.readouterr().err


def test_a_truncated_skeleton_line_is_refused_with_its_line(data_dir, tmp_path):
    root = _copy_one(data_dir, tmp_path, "9 2 3 1 9 18 57\n")
    path = root / ONE
    lines = path.read_text().splitlines()
    lines[4] = " ".join(lines[4].split()[:40])
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError) as e:
        load_any(path)
    assert str(e.value) == f"{path}:5: expected 66 numbers (22 joints x 3), got 40 (truncated?)"


def test_a_skeleton_file_cut_at_a_line_end_is_refused_against_its_listing(data_dir, tmp_path, capsys):
    root = _copy_one(data_dir, tmp_path, "9 2 3 1 9 18 57\n")
    path = root / ONE
    path.write_text("\n".join(path.read_text().splitlines()[:10]) + "\n")
    with pytest.raises(DataError) as e:
        load_any(path)
    listing = (root / "train_gestures.txt").resolve()
    assert str(e.value) == f"{path}: 10 skeleton lines, but {listing}:1 lists 57 frames (cut short?)"
    assert main(["replay", str(path), "--json"]) == 2
    assert capsys.readouterr().err.strip().endswith("lists 57 frames (cut short?)")


def test_a_shrec_folder_without_its_listing_says_what_it_lacks(data_dir, tmp_path):
    root = _copy_one(data_dir, tmp_path, "")
    (root / "train_gestures.txt").unlink()
    with pytest.raises(DataError, match=r"a SHREC'17 / DHG folder without its listing: put its \*_gestures.txt"):
        scan(root)


def test_a_bad_listing_line_and_a_bad_class_count_are_refused(data_dir, tmp_path):
    root = _copy_one(data_dir, tmp_path, "9 2 3 1 9 17 57\n")
    with pytest.raises(DataError, match=r"train_gestures.txt:1: gesture 9, finger 2, label14 9, label28 17"):
        scan(root)
    (root / "train_gestures.txt").write_text("9 2 3 1 9 18 57\n")
    with pytest.raises(ConfigError, match="classes: must be 14 or 28, got 20"):
        scan(root, classes=20)
    assert shrec.listing_of(root) == root / "train_gestures.txt"


def _mini_shrec(data_dir, tmp_path):
    """Swipes up and down, one finger and whole hand, of subjects 2 and 3: a small SHREC folder."""
    src, root = data_dir / "shrec17", tmp_path / "mini"
    keep = []
    for line in (src / "train_gestures.txt").read_text().splitlines():
        g, f, s, e = map(int, line.split()[:4])
        if g in (9, 10) and s in (2, 3) and e <= 2:
            rel = f"gesture_{g}/finger_{f}/subject_{s}/essai_{e}/skeletons_world.txt"
            if (src / rel).is_file():
                (root / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(src / rel, root / rel)
                keep.append(line)
    (root / "train_gestures.txt").write_text("\n".join(keep) + "\n")
    return root


def test_eval_takes_the_class_count_from_the_model_and_refuses_another(data_dir, tmp_path, capsys):
    root, model = _mini_shrec(data_dir, tmp_path), tmp_path / "m28"
    assert main(["train", "dynamic", "--data", str(root), "--classes", "28", "--out", str(model), "--json"]) == 0
    assert set(json.loads(capsys.readouterr().out)["classes"]) == {
        "swipe_up_finger",
        "swipe_up_hand",
        "swipe_down_finger",
        "swipe_down_hand",
    }
    assert main(["eval", "--model", str(model), "--data", str(root), "--json"]) == 0  # 28, as the model's
    out = json.loads(capsys.readouterr().out)
    assert out["accuracy"] > 0.5 and out["skipped"] == 0 and out["templates"] > 0
    assert main(["eval", "--model", str(model), "--data", str(root), "--classes", "14"]) == 2
    assert capsys.readouterr().err == f"--classes: the model {model} knows SHREC's 28 classes, not 14\n"


def test_classes_is_refused_on_a_folder_that_is_not_shrecs(data_dir, tmp_path, capsys):
    args = ["train", "dynamic", "--data", str(data_dir / "guinevere"), "--classes", "28", "--out", str(tmp_path / "m")]
    assert main(args) == 2
    assert capsys.readouterr().err == (
        f"--classes: only for SHREC'17 / DHG folders (with a *_gestures.txt listing); {data_dir / 'guinevere'} has none\n"
    )
    assert not (tmp_path / "m").exists()
