"""The deterministic recognizer on synthetic performances and real data, as a user runs it."""

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml

from gesturefsm.cli import main
from gesturefsm.hand.features import FEATURE_INDEX, N_FEATURES, ProcessedFrame
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability, wander_script
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer
from gesturefsm.recognize.rules.gestureset import load_gestures

GS = load_gestures()
STATIC = [g.name for g in GS.static]


def run(script, seed, gs=GS):
    """(frame label, recognition of the right hand) for every frame with a right hand."""
    pipe, rec = HandPipeline(), DeterministicRecognizer(gs)
    out = []
    for step in pipe.run(SyntheticHand(script, Variability(seed=seed))):
        r = rec.update(step.frame.timestamp, step.processed, pipe.memory).get("right")
        out.append((step.frame.label, r))
    return out


@pytest.fixture(scope="module")
def performances():
    return [run(None, seed) for seed in range(4)]


def test_static_gestures_are_recognised_once_held(performances):
    total, right, judged, judged_right = Counter(), Counter(), Counter(), Counter()
    for perf in performances:
        for label, r in perf:
            if label in STATIC and r is not None:
                total[label] += 1
                right[label] += r.top == label
                if r.top != "unknown":  # confidence dips: the recognizer abstains
                    judged[label] += 1
                    judged_right[label] += r.top == label
    for name in STATIC:
        assert judged_right[name] / judged[name] >= 0.98, name
        assert right[name] / total[name] >= 0.95, name  # dips of tracking confidence included
    assert sum(right.values()) / sum(total.values()) >= 0.98


def test_dynamic_gestures_are_detected_and_nothing_else_fires(performances):
    hits = Counter()
    wrong = 0
    for perf in performances:
        for label, r in perf:
            for name in r.fired if r else []:
                if name == label:
                    hits[name] += 1
                else:
                    wrong += 1
    assert sum(hits.values()) / (len(DYNAMIC_NAMES) * len(performances)) >= 0.95
    assert max(hits.values()) <= len(performances)  # each performed gesture fires once
    assert wrong == 0


def test_ordinary_motion_fires_at_most_once_a_minute():
    fires, minutes = 0, 0.0
    for seed in range(3):
        script = wander_script(seed, 60)
        minutes += SyntheticHand(script, Variability(seed=seed)).duration / 60
        fires += sum(len(r.fired) for _, r in run(script, seed) if r)
    assert fires / minutes <= 1.0


def _pf(t, **features):
    x = np.full(N_FEATURES, 0.5)
    x[FEATURE_INDEX["confidence"]] = 1.0
    for k, v in features.items():
        x[FEATURE_INDEX[k.replace("__", ".")]] = v
    return ProcessedFrame(t, "right", 1, x)


FIST = {f"oc__{f}": 0.2 for f in ("thumb", "index", "middle", "ring", "pinky")}


def test_hysteresis_onset_hold_offset_and_no_hand():
    """A fist for 1.2 s, the index half open (inside its 0.6..0.8 band), then open, then the hand goes."""
    rec = DeterministicRecognizer(GS)
    events = []
    t = 0.0
    for oc in [0.2] * 120 + [0.7] * 10 + [0.9] * 5:
        r = rec.update(t, {"right": _pf(t, **{**FIST, "oc__index": oc})})["right"]
        events += [(e.kind, e.gesture, round(e.held_s, 2)) for e in r.events]
        t += 0.01
    events += [(e.kind, e.gesture, round(e.held_s, 2)) for e in rec.update(t, {})["right"].events]
    # grab holds through the band and ends only when the index passes its "on" threshold
    assert events == [
        ("onset", "grab", 0.0),
        ("hold", "grab", 0.5),
        ("hold", "grab", 1.0),
        ("offset", "grab", 1.3),
        ("onset", "point", 0.0),
        ("offset", "point", 0.05),
        ("onset", "no_hand", 0.0),
    ]


def test_low_confidence_is_unknown_not_none():
    rec = DeterministicRecognizer(GS)
    r = rec.update(0.0, {"right": _pf(0.0, **{**FIST, "confidence": GS.min_confidence / 2})})["right"]
    assert r.top == "unknown" and not r.active.any()
    assert [(e.kind, e.gesture) for e in r.events] == [("onset", "unknown")]


def test_value_gesture_maps_pinch_distance_to_0_1():
    rec = DeterministicRecognizer(GS)
    vals = [
        rec.update(i * 0.01, {"right": _pf(i * 0.01, dist__thumb_index=d)})["right"].values["pinch_value"]
        for i, d in enumerate([0.0, 0.05, 0.10, 0.14, 0.07])
    ]
    assert vals[:3] == pytest.approx([0.0, 0.5, 1.0])
    assert vals[3] == 1.0 and vals[4] == pytest.approx(0.5)  # running max grew to 0.14


def test_eval_on_mmhgr_reports_accuracy_and_json(data_dir, tmp_path, capsys):
    args = [
        "eval",
        "--recognizer",
        "deterministic",
        "--data",
        str(data_dir / "mmhgr"),
        "--labels",
        "examples/labels/mmhgr.yaml",
        "--json",
        "--plot",
        str(tmp_path / "cm.png"),
    ]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) >= {"accuracy", "per_class", "confusion", "labels", "abstention_rate"}
    assert len(out["confusion"]) == len(out["labels"])
    assert out["accuracy"] > 0.70
    assert out["per_class"]["victory"]["recall"] > 0.85
    assert (tmp_path / "cm.png").stat().st_size > 1000


def _on_off(data):
    """YAML 1.1 reads the keys ``on``/``off`` as booleans: back to the names gesture files use."""
    if isinstance(data, dict):
        return {
            ({True: "on", False: "off"}.get(k, k) if isinstance(k, bool) else k): _on_off(v) for k, v in data.items()
        }
    if isinstance(data, list):
        return [_on_off(v) for v in data]
    return data


def test_tune_on_some_users_helps_on_the_others(data_dir, tmp_path, capsys):
    # from the author's thresholds (the shipped ones were already chosen on these users), set
    # by their keys: whatever the shipped file holds today, tuning starts from the thesis's values
    data = _on_off(yaml.safe_load(Path(GS.path).read_text()))
    data["min_confidence"] = 0.3
    data["latches"]["open"]["thumb"] = {"on": 0.94, "off": 0.85}
    data["latches"]["open"]["pinky"] = {"on": 0.8, "off": 0.6}
    thumbs_up = next(g for g in data["static"] if g["name"] == "thumbs_up")
    thumbs_up["when"] = [{"feature": "dir.thumb.distal.y", "above": 0.5, "off": 0.3}]
    (tmp_path / "author.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    train = ",".join(f"user_{i:02d}" for i in range(1, 13))
    test = ",".join(f"user_{i:02d}" for i in range(13, 19))
    out_file = tmp_path / "tuned.yaml"
    assert (
        main(
            [
                "tune",
                "--data",
                str(data_dir / "mmhgr"),
                "--labels",
                "examples/labels/mmhgr.yaml",
                "--gestures",
                str(tmp_path / "author.yaml"),
                "--users",
                train,
                "--test-users",
                test,
                "--out",
                str(out_file),
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["after"] > out["before"]
    assert out["test_tuned"] > out["test_untuned"] + 0.05
    assert main(["check", str(out_file)]) == 0


def test_unmapped_labels_and_unknown_users_are_usage_errors(data_dir, capsys):
    assert main(["eval", "--data", str(data_dir / "mmhgr")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(
        "label 'C' is not a gesture of the gesture file; map it with --labels (to a gesture name or none)"
    )
    assert (
        main(
            ["eval", "--data", str(data_dir / "mmhgr"), "--labels", "examples/labels/mmhgr.yaml", "--users", "user_99"]
        )
        == 2
    )
    assert "--users: no user 'user_99' in the data" in capsys.readouterr().err


def test_tune_in_worker_processes_gives_the_same_file(tmp_path):
    from gesturefsm.hand.dataset import scan
    from gesturefsm.hand.recording import save_recording
    from gesturefsm.learn.evaluate import prepare
    from gesturefsm.learn.tune import tune

    # one hold of each pose, bent enough that the shipped thresholds miss some frames: the search
    # moves thresholds, so the two ways of scoring it have something to agree on
    for pose in ("grab", "point", "victory", "open_hand"):
        src = SyntheticHand([{"pose": pose, "hold": 0.6}], Variability(seed=11, pose_jitter_deg=20.0))
        save_recording(tmp_path / "u" / f"{pose}-1.npz", src, label=pose)
    data = prepare(scan(tmp_path), {}, set(GS.names))
    one = tune(GS, data, passes=1)
    two = tune(GS, data, passes=1, workers=2)
    assert one.raw != GS.raw and one.after > one.before
    assert one.raw == two.raw and one.after == two.after
