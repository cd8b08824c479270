"""Every live recognizer is one protocol; its kind comes from the model card; a new kind is one module."""

import json

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import SyntheticHand, Variability, mixed_script
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic.data import synthetic_dynamic
from gesturefsm.recognize.dynamic.spotter import DynamicSpotter
from gesturefsm.recognize.factory import make_recognizer, recognizer_for, recognizer_for_model_dir
from gesturefsm.recognize.kinds import RECOGNIZERS, Parts
from gesturefsm.recognize.recognizer import PoseReading, Recognizer
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer
from gesturefsm.recognize.rules.gestureset import load_gestures
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.recognize.static.poseset import pose_features

GS = load_gestures()
POSES = ("grab", "open_hand", "point")  # a model's classes, sorted


def _hold(pose: str, seed: int, s: float = 1.0):
    return SyntheticHand([{"pose": pose, "hold": s}], Variability(seed=seed))


def _run(rec, frames):
    """Every right-hand recognition of ``frames`` through the hand stage and ``rec``."""
    pipe, out = HandPipeline(), []
    for step in pipe.run(frames):
        r = rec.update(step.frame.timestamp, step.processed, pipe.memory, independent=step.frame.independent)
        if "right" in r:
            out.append(r["right"])
    return out


@pytest.fixture(scope="module")
def static_dir(tmp_path_factory):
    """A BNN trained on three held poses of the synthetic hand."""
    x, labels = [], []
    for seed in range(3):
        for pose in POSES:
            for step in HandPipeline().run(_hold(pose, 100 + seed, 0.6)):
                pf = step.processed.get("right")
                if pf is not None and step.frame.label == pose and pf["confidence"] > 0.5:
                    x.append(pose_features(pf.values)[0])
                    labels.append(pose)
    m = staticmodel.train(np.array(x), labels, "bnn", seed=0)
    return staticmodel.save(m, tmp_path_factory.mktemp("static") / "bnn")


@pytest.fixture(scope="module")
def dynamic_model():
    data = synthetic_dynamic(users=2, reps=2)
    return dynamicmodel.train(data.tracks, data.labels, data.users)


@pytest.fixture(scope="module")
def dynamic_dir(tmp_path_factory, dynamic_model):
    return dynamicmodel.save(dynamic_model, tmp_path_factory.mktemp("dynamic") / "knn")


def test_the_rules_a_static_model_a_dynamic_model_and_both_are_one_protocol(static_dir, dynamic_dir):
    built = {
        "rules": DeterministicRecognizer(GS),
        "rules from the factory": recognizer_for(GS),
        "static": recognizer_for_model_dir(GS, static_dir),
        "dynamic": recognizer_for_model_dir(GS, dynamic_dir),
        "both": make_recognizer(GS, static_dir, dynamic_dir),
    }
    for what, rec in built.items():
        assert isinstance(rec, Recognizer), what
        recs = _run(rec, _hold("grab", 7))
        assert recs and recs[-1].names == rec.names, what
        rec.reset()
        assert rec.update(0.0, {}) == {}, what  # forgotten: no hand was there to lose
    assert built["rules"].abstain_below is None and built["dynamic"].abstain_below is None
    assert built["static"].abstain_below == built["both"].abstain_below is not None


def test_a_static_model_names_the_pose_with_its_probabilities(static_dir):
    rec = recognizer_for_model_dir(GS, static_dir)
    assert rec.names == POSES
    last = _run(rec, _hold("grab", 11))[-1]
    assert last.top == "grab" and last.probabilities is not None
    assert dict(zip(last.names, last.active.tolist()))["grab"]
    rules = _run(DeterministicRecognizer(GS), _hold("grab", 11))[-1]
    assert rules.top == "grab" and rules.probabilities is None and rules.names != POSES


def test_a_dynamic_model_spots_on_each_hand_what_its_spotter_spots(dynamic_model, dynamic_dir):
    frames = list(SyntheticHand(mixed_script(5, gestures=4), Variability(seed=4321)))
    spotter, spotted = DynamicSpotter(dynamic_model), []
    for st in HandPipeline().run(frames):
        pf = st.processed.get("right")
        if (d := spotter.update(st.frame.timestamp, pf.hand if pf is not None else None)) is not None:
            spotted.append((d.gesture, round(d.t, 6)))
    assert spotted
    recs = _run(recognizer_for_model_dir(GS, dynamic_dir), frames)
    fired = [(g, round(r.t, 6)) for r in recs for g in r.fired]
    assert fired == spotted  # the gesture file's own detectors are off: the model alone spots
    onsets = [(e.gesture, e.source) for r in recs for e in r.events if e.kind == "onset" and e.source == "dynamic"]
    assert onsets == [(g, "dynamic") for g, _ in spotted]


def test_a_static_and_a_dynamic_model_together_each_replace_their_part_of_the_rules(static_dir, dynamic_dir):
    frames = list(SyntheticHand(mixed_script(5, gestures=4), Variability(seed=4321)))
    both = _run(make_recognizer(GS, static_dir, dynamic_dir), frames)
    dynamic_only = _run(recognizer_for_model_dir(GS, dynamic_dir), frames)
    assert [r.fired for r in both] == [r.fired for r in dynamic_only]
    assert all(r.names == POSES and (r.probabilities is not None or r.top == "unknown") for r in both)


def test_the_abstention_threshold_is_the_static_models_and_the_rules_have_none(static_dir):
    rec = recognizer_for_model_dir(GS, static_dir)
    rec.set_abstain_below(0.99)
    assert rec.abstain_below == 0.99
    with pytest.raises(ValueError, match=r"an abstention threshold is a probability in \[0, 1\], got 2"):
        rec.set_abstain_below(2)
    with pytest.raises(ValueError, match="the rules have no abstention threshold"):
        DeterministicRecognizer(GS).set_abstain_below(0.5)


def _card_format(folder, fmt):
    card = json.loads((folder / modelcard.CARD).read_text())
    card["format"] = fmt
    (folder / modelcard.CARD).write_text(json.dumps(modelcard.seal(card)))


def test_an_unknown_kind_is_refused_at_the_card_with_the_closest_kind(tmp_path, static_dir, capsys):
    import shutil

    d = tmp_path / "m"
    shutil.copytree(static_dir, d)
    _card_format(d, "gesturefsm-statc-model")
    with pytest.raises(ConfigError) as e:
        recognizer_for_model_dir(GS, d)
    assert str(e.value).startswith(
        f"{d / 'card.json'}: card.json: unknown recognizer kind 'gesturefsm-statc-model'; "
        "did you mean 'gesturefsm-static-model'? (known: "
    )
    assert main(["recognize", "--model", str(d), "--source", "synthetic"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].endswith("did you mean 'gesturefsm-static-model'? (known: " + ", ".join(sorted(RECOGNIZERS)) + ")")


def test_a_model_in_the_others_place_is_refused_at_its_card(static_dir, dynamic_dir):
    with pytest.raises(
        ConfigError, match=r"card.json: card.json: format 'gesturefsm-dynamic-model' is no static model"
    ):
        make_recognizer(GS, static_model=dynamic_dir)
    with pytest.raises(ConfigError, match=r"card.json: format 'gesturefsm-static-model' is no dynamic model"):
        make_recognizer(GS, dynamic_model=static_dir)


class AlwaysGrab:
    """A pose namer that sees a grab in every frame: the smallest kind there is."""

    names = ("grab",)
    abstain_below = None

    def __init__(self, gestures):
        pass

    def name(self, x, t):
        return PoseReading(np.ones(1, bool), "grab")

    def reset(self):
        pass

    def set_gestures(self, gestures):
        pass

    def set_abstain_below(self, max_prob):
        raise ValueError("no threshold")


@pytest.fixture
def always_grab_kind():
    """A kind registered as its own module would register it, and forgotten after."""
    RECOGNIZERS.register("always-grab", lambda model_dir: Parts(poses=AlwaysGrab))
    yield "always-grab"
    RECOGNIZERS.unregister("always-grab")


def test_a_new_kind_is_one_registration_and_its_cards_build_it(tmp_path, always_grab_kind):
    d = modelcard.write(tmp_path / "m", {"w": np.zeros(1)}, {"format": always_grab_kind, "version": 1})
    rec = recognizer_for_model_dir(GS, d)
    assert isinstance(rec, Recognizer) and rec.names == ("grab",)
    recs = _run(rec, _hold("open_hand", 3, 0.3))
    assert {r.top for r in recs} == {"grab"}  # the kind's part named the pose, whatever the hand did
    assert [e.kind for e in recs[0].events] == ["onset"]  # events are the frame recognizer's, as for any kind
