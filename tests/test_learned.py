"""Learned static recognizers as a user trains and loads them; model files that lie are refused."""

import json

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.recognize.static.learned import auroc, ece
from gesturefsm.recognize.static.poseset import POSE_FEATURES

N_F = len(POSE_FEATURES)


def _toy(n=300, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.normal(0, 3, (3, N_F))
    y = rng.integers(0, 3, n)
    return centres[y] + rng.normal(0, 1, (n, N_F)), [f"c{i}" for i in y]


def test_gp_numpy_predictor_equals_gpytorch():
    x, labels = _toy()
    m = staticmodel.train(x, labels, "gp", epochs=5)
    z = m.features_from_pose(x[:40])
    mean, var = m.clf.latent(z)
    tmean, tvar = m.clf.latent_torch(z)
    np.testing.assert_allclose(mean, tmean, atol=1e-3)
    np.testing.assert_allclose(var, tvar, atol=1e-3, rtol=1e-3)


def test_calibration_helpers():
    p = np.array([[0.9, 0.1], [0.8, 0.2], [0.6, 0.4], [0.7, 0.3]])
    assert ece(p, np.array([0, 0, 0, 0])) == pytest.approx(0.25)  # right every time, 75% sure on average
    assert auroc(np.array([3.0, 4.0]), np.array([1.0, 2.0])) == 1.0
    assert auroc(np.array([1.0, 2.0]), np.array([1.0, 2.0])) == 0.5


@pytest.mark.parametrize("kind", ["gp", "bnn"])
def test_train_save_load_predict_round_trip(tmp_path, kind):
    x, labels = _toy()
    m = staticmodel.train(x, labels, kind, epochs=30 if kind == "gp" else 100)
    m.abstain = staticmodel.Abstain(max_prob=0.5)
    staticmodel.save(m, tmp_path / "m")
    card = json.loads((tmp_path / "m" / "card.json").read_text())
    assert card["format"] == "gesturefsm-static-model" and card["classes"] == ["c0", "c1", "c2"]
    assert len(card["features"]) == N_F and card["training"]["samples"] == 300
    back = staticmodel.load(tmp_path / "m")
    z = m.features_from_pose(x[:50])
    p1, *_ = m.predict_features(z)
    p2, _, _, lab = back.predict_features(back.features_from_pose(x[:50]))
    np.testing.assert_allclose(p1, p2, atol=1e-5)
    truth = np.array([int(l[1]) for l in labels[:50]])
    assert (p2.argmax(1) == truth).mean() > 0.9
    assert set(lab) <= {"c0", "c1", "c2", "unknown"}


def test_tampered_or_mismatched_models_are_refused(tmp_path):
    x, labels = _toy()
    staticmodel.save(staticmodel.train(x, labels, "bnn", epochs=5), tmp_path / "m")
    w = tmp_path / "m" / "weights.safetensors"
    data = bytearray(w.read_bytes())
    data[-10] ^= 0xFF
    w.write_bytes(bytes(data))
    with pytest.raises(ConfigError, match="weights.safetensors: weights.safetensors does not match the card"):
        staticmodel.load(tmp_path / "m")
    staticmodel.save(staticmodel.train(x, labels, "bnn", epochs=5), tmp_path / "n")
    card = json.loads((tmp_path / "n" / "card.json").read_text())
    card["feature_set"] = "pose_v0"  # sealed again: a model made by other code, not an edit
    (tmp_path / "n" / "card.json").write_text(json.dumps(modelcard.seal(card)))
    with pytest.raises(
        ConfigError, match="trained on features 'pose_v0' that are not this code's \\(pose_v1, pose_v2, pose_hand\\)"
    ):
        staticmodel.load(tmp_path / "n")
    with pytest.raises(ConfigError, match="not a model folder"):
        staticmodel.load(tmp_path)


def test_abstention_rule_parsing():
    assert staticmodel.Abstain.parse("max_prob=0.7,epistemic=0.2") == staticmodel.Abstain(0.7, None, 0.2)
    assert staticmodel.Abstain.parse("none") == staticmodel.Abstain(None, None, None)
    with pytest.raises(ConfigError, match="abstain: unknown abstention test 'confidence'"):
        staticmodel.Abstain.parse("confidence=0.5")


def test_train_and_eval_commands_on_real_users(tmp_path, capsys, data_dir):
    held_out = "user_02,user_09,user_16"
    assert (
        main(
            [
                "train",
                "static",
                "--model",
                "bnn",
                "--data",
                str(data_dir / "mmhgr"),
                "--exclude-users",
                held_out,
                "--out",
                str(tmp_path / "bnn"),
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert len(out["classes"]) == 16
    assert (
        main(
            ["eval", "--model", str(tmp_path / "bnn"), "--data", str(data_dir / "mmhgr"), "--users", held_out, "--json"]
        )
        == 0
    )
    rep = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(rep) >= {"accuracy", "ece", "abstention_rate", "accuracy_judged", "confusion", "labels"}
    assert rep["accuracy_judged"] > 0.85 and rep["ece"] < 0.1


def test_a_model_remembers_its_pose_feature_set(tmp_path):
    from gesturefsm.recognize.static.poseset import POSE_SETS

    n = len(POSE_SETS.get("pose_v2").names)
    rng = np.random.default_rng(3)
    centres = rng.normal(0, 3, (2, n))
    y = rng.integers(0, 2, 200)
    m = staticmodel.train(
        centres[y] + rng.normal(0, 1, (200, n)), [f"c{i}" for i in y], "gp", epochs=5, feature_set="pose_v2"
    )
    back = staticmodel.load(staticmodel.save(m, tmp_path / "v2"))
    assert back.feature_set == "pose_v2" and len(back.mean) == n == 111
    card = json.loads((tmp_path / "v2" / "card.json").read_text())
    assert card["feature_set"] == "pose_v2" and card["features"][-1] == "hand_dir.pinky.distal.z"


def test_calibration_fits_a_temperature_on_held_out_users_and_keeps_it(tmp_path):
    x, labels = _toy(n=240)
    users = [f"u{i % 4}" for i in range(len(labels))]
    m = staticmodel.train(x, labels, "gp", epochs=5, calibrate_users=users)
    assert m.clf.temperature in staticmodel.TEMPERATURES
    assert m.card["calibration"]["split"] == [["u0", "u2"], ["u1", "u3"]]
    back = staticmodel.load(staticmodel.save(m, tmp_path / "cal"))
    assert back.clf.temperature == m.clf.temperature
    np.testing.assert_allclose(
        back.predict_features(back.features_from_pose(x[:5]))[0], m.predict_features(m.features_from_pose(x[:5]))[0]
    )
    with pytest.raises(ConfigError, match="calibrate: calibration needs recordings of at least two users"):
        staticmodel.train(x, labels, "gp", epochs=2, calibrate_users=["u0"] * len(labels))
