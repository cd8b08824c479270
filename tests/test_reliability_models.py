"""Learned models fail closed: non-finite in or out is ``unknown``; a card that lies does not load."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from gesturefsm.errors import ConfigError
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.dynamic import formats as dynamicformats
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.recognize.dynamic.model import DynamicModel, Options
from gesturefsm.recognize.static.learned import ece
from gesturefsm.recognize.static.poseset import POSE_FEATURES
from gesturefsm.recognize.dynamic.trajectory import TrajectorySpec

N_F = len(POSE_FEATURES)


@pytest.fixture(scope="module")
def static_model():
    rng = np.random.default_rng(0)
    centres = rng.normal(0, 3, (3, N_F))
    y = rng.integers(0, 3, 300)
    return staticmodel.train(centres[y] + rng.normal(0, 1, (300, N_F)), [f"c{i}" for i in y], "bnn", epochs=20)


def _edit_card(folder, change, reseal=True):
    path = folder / "card.json"
    card = json.loads(path.read_text())
    change(card)
    path.write_text(json.dumps(modelcard.seal(card) if reseal else card))
    return path


def test_nan_features_are_unknown_never_a_confident_class(static_model):
    m = dataclasses.replace(static_model, abstain=staticmodel.Abstain(None, None, None))  # never abstains
    z = np.zeros((3, N_F))
    z[1, 4] = np.nan
    z[2, :] = np.inf
    probs, _, _, labels = m.predict_features(z)
    assert labels[0] != "unknown" and list(labels[1:]) == ["unknown", "unknown"]


def test_nan_probabilities_are_unknown_even_with_abstention_off(static_model):
    class Broken:  # a classifier whose output went NaN (NaN < max_prob is false: it used to say class 0)
        def predict(self, z):
            n = len(z)
            return np.full((n, 3), np.nan), np.full(n, np.nan), np.full(n, np.nan)

    for rule in (staticmodel.Abstain(), staticmodel.Abstain(None, None, None)):
        m = staticmodel.StaticModel("bnn", ["c0", "c1", "c2"], static_model.mean, static_model.std, Broken(), rule)
        assert list(m.predict_features(np.zeros((2, N_F)))[3]) == ["unknown", "unknown"]


def test_nan_probabilities_never_report_ece_zero():
    p = np.array([[0.9, 0.1], [np.nan, np.nan]])
    assert np.isnan(ece(p, np.array([0, 0])))
    assert ece(np.array([[0.9, 0.1]]), np.array([0])) == pytest.approx(0.1)


@pytest.mark.parametrize(
    "value, message",
    [
        (0, "card.json: temperature must be within [0.001, 1000], got 0"),
        (-2.0, "card.json: temperature must be within [0.001, 1000], got -2"),
        (1e-300, "card.json: temperature must be within [0.001, 1000], got 1e-300"),
        (1e300, "card.json: temperature must be within [0.001, 1000], got 1e+300"),
        ("warm", "card.json: temperature must be a finite number, got 'warm'"),
    ],
)
def test_a_card_with_a_bad_temperature_does_not_load(tmp_path, static_model, value, message):
    out = staticmodel.save(static_model, tmp_path / "m")
    path = _edit_card(out, lambda c: c.update(temperature=value))
    with pytest.raises(ConfigError) as e:
        staticmodel.load(out)
    assert str(e.value) == f"{path}: {message}"


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_a_nan_or_infinite_temperature_does_not_load(tmp_path, static_model, literal):
    out = staticmodel.save(static_model, tmp_path / "m")
    path = out / "card.json"
    path.write_text(path.read_text().replace('"temperature": 1.0', f'"temperature": {literal}'))
    with pytest.raises(ConfigError) as e:
        staticmodel.load(out)
    assert str(e.value) == f"{path}: JSON: {literal} is not a number JSON allows"


def test_a_zero_norm_std_does_not_load(tmp_path, static_model):
    m = staticmodel.StaticModel(
        static_model.kind,
        static_model.classes,
        static_model.mean,
        np.where(np.arange(N_F) == 7, 0.0, static_model.std),
        static_model.clf,
    )
    out = staticmodel.save(m, tmp_path / "m")
    with pytest.raises(ConfigError, match="weights.safetensors: norm.std must be positive: feature 7 has 0"):
        staticmodel.load(out)


def test_nan_weights_do_not_load(tmp_path, static_model):
    out = staticmodel.save(static_model, tmp_path / "m")
    m = staticmodel.load(out)
    with torch.no_grad():
        m.clf.l1.mu[0, 0] = float("nan")
    staticmodel.save(m, tmp_path / "n")  # saved with honest checksums: the values themselves are refused
    with pytest.raises(ConfigError, match="weights.safetensors: tensor 'l1.mu' holds non-finite values"):
        staticmodel.load(tmp_path / "n")


def test_swapping_two_class_names_in_the_card_is_detected(tmp_path, static_model):
    out = staticmodel.save(static_model, tmp_path / "m")
    path = _edit_card(out, lambda c: c.update(classes=["c1", "c0", "c2"]), reseal=False)
    with pytest.raises(ConfigError) as e:
        staticmodel.load(out)
    assert str(e.value) == f"{path}: card.json does not match its card_sha256 (edited or damaged since it was saved)"


def test_a_version_1_card_is_refused_with_the_reason(tmp_path, static_model):
    out = staticmodel.save(static_model, tmp_path / "m")
    path = _edit_card(out, lambda c: (c.update(version=1), c.pop("card_sha256")), reseal=False)
    with pytest.raises(ConfigError) as e:
        staticmodel.load(out)
    assert str(e.value) == (
        f"{path}: card.json: version 1 cards carry no checksum of their own, so a changed "
        "card could not be detected (version 2 seals it): train the model again"
    )


def test_a_card_missing_classes_is_a_clear_error(tmp_path, static_model):
    out = staticmodel.save(static_model, tmp_path / "m")
    path = _edit_card(out, lambda c: c.pop("classes"))
    with pytest.raises(ConfigError) as e:
        staticmodel.load(out)
    assert str(e.value) == f"{path}: card.json: classes must be a list of distinct names, got None"


def test_an_oversized_model_file_is_refused_before_reading(tmp_path, static_model, monkeypatch):
    out = staticmodel.save(static_model, tmp_path / "m")
    monkeypatch.setattr(modelcard, "MAX_WEIGHTS_BYTES", 1000)
    with pytest.raises(ConfigError, match=r"weights.safetensors: \d+ bytes is over the size limit of 1000 for a model"):
        staticmodel.load(out)


def _dynamic(tmp_path):
    spec = TrajectorySpec()
    rng = np.random.default_rng(1)
    templates = rng.normal(size=(6, spec.length // 2, spec.width))
    m = DynamicModel(spec, Options(), ["a", "b"], templates, np.array([0, 0, 0, 1, 1, 1]), temperature=1.0)
    return m, dynamicmodel.save(m, tmp_path / "d")


def test_a_dynamic_model_says_unknown_for_a_nan_trajectory(tmp_path):
    m, out = _dynamic(tmp_path)
    back = dynamicformats.load(out)
    good = m.templates[0].repeat(2, axis=0)
    bad = good.copy()
    bad[3, 2] = np.nan
    pred = back.predict_series([good, bad])
    assert pred.labels == ["a", "unknown"]


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda c: c.update(temperature=0), "card.json: temperature must be within [0.001, 1000], got 0"),
        (lambda c: c.update(temperature=1e300), "card.json: temperature must be within [0.001, 1000], got 1e+300"),
        (lambda c: c.update(reject="far"), "card.json: reject must be a finite number, got 'far'"),
        (lambda c: c.update(reject=-5), "card.json: reject must be within [0, 1e+06], got -5"),
        (lambda c: c.update(margin_fit=[1e308, 0.0]), "card.json: margin_fit must be within [-1000, 1000], got 1e+308"),
        (lambda c: c["options"].update(k=10**9), "card.json: k: must be at most 1000, got 1000000000"),
        (lambda c: c["options"].update(min_prob=2), "card.json: min_prob: must be a number within [0, 1], got 2"),
        (lambda c: c["options"].update(k="one"), "card.json: k: must be a whole number, got 'one'"),
        (lambda c: c.update(margin_fit=[1.0]), "card.json: margin_fit must be [a, b] or null, got [1.0]"),
    ],
)
def test_a_dynamic_card_with_bad_numbers_does_not_load(tmp_path, change, message):
    _, out = _dynamic(tmp_path)
    path = _edit_card(out, change)
    with pytest.raises(ConfigError) as e:
        dynamicformats.load(out)
    assert str(e.value) == f"{path}: {message}"


def _net(tmp_path):
    from gesturefsm.recognize.dynamic import net

    o = net.NetOptions(members=1, filters=4, hidden=8)
    return net.save(net.NetModel(o, ["a", "b"], net.DDNet(2, o.filters, o.hidden, o.dropout, o.pose)), tmp_path / "n")


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda c: c["options"].update(filters=4.5), "card.json: options.filters must be a whole number, got 4.5"),
        (lambda c: c["options"].update(hidden="8"), "card.json: options.hidden must be a whole number, got '8'"),
        (lambda c: c["options"].update(pose="yes"), "card.json: options.pose must be true or false, got 'yes'"),
        (lambda c: c["options"].update(dropout=None), "card.json: options.dropout must be a finite number, got None"),
        (lambda c: c["options"].update(layers=3), "card.json: options.layers is no option of the network"),
        (lambda c: c.update(options=[1]), "card.json: options must be an object, got [1]"),
    ],
)
def test_a_network_card_whose_options_have_the_wrong_type_does_not_load(tmp_path, change, message):
    out = _net(tmp_path)
    assert dynamicformats.load(out).classes == ["a", "b"]
    path = _edit_card(out, change)
    with pytest.raises(ConfigError) as e:  # not torch's TypeError from deep inside a layer
        dynamicformats.load(out)
    assert str(e.value) == f"{path}: {message}"
