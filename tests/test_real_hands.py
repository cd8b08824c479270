"""Real recorded hands in the closed loop: the operator shows its poses with a person's frames."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.hand.handbank import load_banks
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.scenario.spec import load_scenario
from gesturefsm.runs.study import run_study, study_text

ROOT = Path(__file__).resolve().parents[1]
MMHGR = ROOT / ".." / "shared" / "data" / "mmhgr"
HANDS_LABELS = ROOT / "examples" / "labels" / "mmhgr_hands.yaml"


def test_a_bank_holds_each_pose_in_its_palm_axes_with_the_trackers_confidence():
    (bank,) = load_banks(MMHGR / "user_01", HANDS_LABELS)
    assert bank.name == "user_01"
    assert {"grab", "open_hand", "point", "pinch"} <= set(bank.poses)
    assert bank.labels["open_hand"] == ["five", "palm"]  # two dataset poses, one operator pose
    assert len(bank.frames["open_hand"]) == 24
    local, conf = bank.at("open_hand", 0.0)
    assert np.isnan(local[:, 0]).all()  # mmhgr has no carp joints: kept missing
    assert (local[1:, 4, 0] > 0.05).all()  # open fingertips lie forward of the palm (u)
    recorded = [f.confidence for f in bank.frames["open_hand"]]
    assert min(recorded) <= conf <= max(recorded)  # the tracker's own confidence
    later, _ = bank.at("open_hand", bank.dwell_s * 3)  # held: the next frames, in turn
    assert not np.allclose(np.nan_to_num(local), np.nan_to_num(later))


def test_the_synthetic_hand_carries_recorded_fingers_on_its_own_palm():
    (bank,) = load_banks(MMHGR / "user_01", HANDS_LABELS)
    hand = SyntheticHand(
        [{"pose": "grab", "hold": 1.0}, {"move": [0.1, 0.25, 0.0], "duration": 0.5}],
        Variability.perfect(seed=3),
        bank=bank,
    )
    frames = [f for f in hand if f.hands]
    held = [f for f in frames if f.label == "grab"]
    assert held and all(np.isnan(f.hands[0].joints[:, 0]).all() for f in held)  # recorded, not synthetic
    recorded = [f.confidence for f in bank.frames["grab"]]
    confidences = {round(f.hands[0].confidence, 4) for f in held}  # the tracker's, not the synthetic's
    assert min(recorded) - 1e-6 <= min(confidences) and max(confidences) <= max(recorded) + 1e-6
    assert len(confidences) > 3
    last = frames[-1].hands[0]
    assert np.allclose(last.palm_position, [0.1, 0.25, 0.0], atol=1e-3)  # the operator's palm, moved
    assert np.linalg.norm(last.joints[1:, 4] - last.palm_position, axis=1).max() < 0.15


def test_a_study_with_real_hands_reports_one_row_per_person():
    out = run_study(
        ROOT / "examples" / "pick_place.yaml",
        1,
        workers=1,
        hands=str(MMHGR),
        hands_labels=str(HANDS_LABELS),
        hands_users=["user_01", "user_02"],
    )
    assert list(out["per_hands"]) == ["user_01", "user_02"]
    assert [r["hands"] for r in out["operators"]] == ["user_01", "user_02"]
    for name, row in out["per_hands"].items():
        mine = [r for r in out["operators"] if r["hands"] == name]  # the row sums that person's runs
        assert row["runs"] == 1 and row["success_rate"] == float(mine[0]["success"])
        assert row["synthetic_poses"] == []  # mmhgr has every pose pick/place needs
        assert row["wrong_actions"] == mine[0]["wrong_actions"]
    assert all(r["sim_s"] > 5 for r in out["operators"])  # real runs
    assert out["success_rate"] == sum(r["success"] for r in out["operators"]) / 2
    text = study_text(out).splitlines()
    assert sum(line.split()[0] in ("user_01", "user_02") for line in text) == 2


def _one_pose_bank(tmp_path: Path) -> Path:
    person = tmp_path / "hands" / "user_01"
    person.mkdir(parents=True)
    shutil.copy(MMHGR / "user_01" / "five.json", person / "five.json")
    return person


def test_a_pose_the_bank_lacks_falls_back_to_the_synthetic_hand_and_the_table_says_so(tmp_path):
    person = _one_pose_bank(tmp_path)
    (tmp_path / "map.yaml").write_text("five: open_hand\n")
    (bank,) = load_banks(person, tmp_path / "map.yaml")
    assert bank.poses == ("open_hand",)
    hand = SyntheticHand(
        [{"pose": "open_hand", "hold": 0.5}, {"pose": "grab", "hold": 0.5}], Variability.perfect(seed=1), bank=bank
    )
    frames = [f for f in hand if f.hands and f.label]
    assert all(np.isnan(f.hands[0].joints[:, 0]).all() for f in frames if f.label == "open_hand")
    assert all(np.isfinite(f.hands[0].joints).all() for f in frames if f.label == "grab")  # synthetic

    out = run_study(
        ROOT / "examples" / "pick_place.yaml", 1, workers=1, hands=str(person), hands_labels=str(tmp_path / "map.yaml")
    )
    assert "grab" in out["per_hands"]["user_01"]["synthetic_poses"]
    assert "open_hand" not in out["per_hands"]["user_01"]["synthetic_poses"]
    row = next(line for line in study_text(out).splitlines() if line.split()[0] == "user_01")
    assert "grab" in row


def test_a_label_map_naming_a_pose_the_data_lacks_is_a_clear_error(tmp_path, capsys):
    person = _one_pose_bank(tmp_path)
    bad = tmp_path / "map.yaml"
    bad.write_text("five: open_hand\nfist_moved: grab\n")
    with pytest.raises(ConfigError) as e:
        load_banks(person, bad)
    assert str(e.value) == (
        f"{bad}:2: label map names 'fist_moved', which no recording in {person.resolve()} has (labels there: five)"
    )
    assert (
        main(
            [
                "study",
                str(ROOT / "examples" / "pick_place.yaml"),
                "--hands",
                str(person),
                "--hands-labels",
                str(bad),
                "--operators",
                "1",
                "--workers",
                "1",
            ]
        )
        == 2
    )
    assert "label map names 'fist_moved'" in capsys.readouterr().err


def test_a_label_map_naming_a_pose_the_operator_cannot_show_is_a_clear_error(tmp_path):
    person = _one_pose_bank(tmp_path)
    bad = tmp_path / "map.yaml"
    bad.write_text("five: wave\n")
    with pytest.raises(ConfigError, match=r"map.yaml:1: label 'five' maps to 'wave', not a pose the operator"):
        load_banks(person, bad)


def test_a_scenario_names_its_hands_and_a_bad_one_fails_when_loaded(tmp_path):
    person = _one_pose_bank(tmp_path)
    text = (ROOT / "examples" / "pick_place.yaml").read_text()
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    (tmp_path / "good_map.yaml").write_text("five: open_hand\n")
    good = text.replace("  skill: default\n", f"  skill: default\n  hands: {person}\n  hands_labels: good_map.yaml\n")
    (tmp_path / "good.yaml").write_text(good)
    sc = load_scenario(tmp_path / "good.yaml")
    assert sc.operator["hands"] == str(person) and sc.operator["hands_labels"] == str(tmp_path / "good_map.yaml")
    (tmp_path / "map.yaml").write_text("five: open_hand\nok: pinch\n")
    bad = good.replace("good_map.yaml", "map.yaml")
    (tmp_path / "bad.yaml").write_text(bad)
    with pytest.raises(ConfigError, match=r"map.yaml:2: label map names 'ok'"):
        load_scenario(tmp_path / "bad.yaml")


def test_hands_that_show_none_of_the_scripts_poses_ask_for_a_label_map(tmp_path, capsys):
    person = _one_pose_bank(tmp_path)  # 'five' is a pose of its own name, but pick/place shows grab and open_hand
    text = (ROOT / "examples" / "pick_place.yaml").read_text()
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    text = text.replace("  skill: default\n", f"  skill: default\n  hands: {person}\n")
    (tmp_path / "s.yaml").write_text(text)
    line = text.splitlines().index(f"  hands: {person}") + 1
    with pytest.raises(ConfigError) as e:
        load_scenario(tmp_path / "s.yaml")
    assert str(e.value) == (
        f"{tmp_path / 's.yaml'}:{line}: operator.hands: no recording of user_01 in {person} shows a pose this "
        "script shows (grab, open_hand; recorded: five): map the dataset's labels to poses with a label map "
        "(hands_labels)"
    )
    args = ["study", "pick_place", "--hands", str(person), "--operators", "1", "--workers", "1"]
    assert main(args) == 2
    assert capsys.readouterr().err.startswith(f"--hands: no recording of user_01 in {person} shows a pose")
    assert main(["study", "pick_place", "--hands-labels", str(HANDS_LABELS), "--operators", "1"]) == 2
    assert capsys.readouterr().err == "--hands-labels: needs hands (a folder of recorded hands)\n"


def test_a_scenarios_unknown_hands_user_is_named_at_its_line(tmp_path):
    text = (ROOT / "examples" / "pick_place.yaml").read_text()
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    extra = f"  hands: {MMHGR}\n  hands_labels: {HANDS_LABELS}\n  hands_user: user_77\n"
    text = text.replace("  skill: default\n", "  skill: default\n" + extra)
    (tmp_path / "s.yaml").write_text(text)
    line = text.splitlines().index("  hands_user: user_77") + 1
    with pytest.raises(ConfigError, match=rf"s.yaml:{line}: operator.hands_user: no person 'user_77' in the hands"):
        load_scenario(tmp_path / "s.yaml")


def test_a_learned_model_trained_on_the_person_tested_is_refused(tmp_path):
    model = tmp_path / "model"
    model.mkdir()
    (model / "card.json").write_text(
        json.dumps({"format": "x", "training": {"data": "../shared/data/mmhgr", "users": ["user_01", "user_03"]}})
    )
    with pytest.raises(
        ConfigError, match="the model was trained on user_01 of ../shared/data/mmhgr: a study tests people it never saw"
    ):
        run_study(
            ROOT / "examples" / "pick_place.yaml",
            1,
            workers=1,
            hands=str(MMHGR / "user_01"),
            hands_labels=str(HANDS_LABELS),
            model=str(model),
        )
