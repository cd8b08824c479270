"""A trained static recognizer on disk: weights (safetensors) + a JSON card; never pickle.

``MODEL_DIR/weights.safetensors`` holds the tensors; ``MODEL_DIR/card.json``
says what they are: format and version, the model kind, the feature set and its
names, the classes, the training set's normalisation, the abstention rule, what
data it was trained on, and the SHA-256 of the weights file; the card is sealed by
its own SHA-256. Loading checks all of it (every number finite, and positive where
it must be) and refuses a model whose card does not match its weights or this code.
A loaded model fails closed: a row whose input or output is not finite is ``unknown``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from gesturefsm.errors import ConfigError, OptionError, content_errors
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.events import UNKNOWN
from gesturefsm.recognize.static.learned import make
from gesturefsm.recognize.static.poseset import FEATURE_SET, POSE_SETS, pose_features

FORMAT = "gesturefsm-static-model"
VERSION = 2  # 2: the card is sealed (card_sha256); version 1 cards are refused with why
RULES = ("max_prob", "entropy", "epistemic")


@dataclass
class Abstain:
    """Say ``unknown`` when the top probability is below ``max_prob``, or the entropy or the
    epistemic uncertainty is above theirs (None: that test is off)."""

    max_prob: float | None = 0.6
    entropy: float | None = None
    epistemic: float | None = None

    def __call__(self, probs: np.ndarray, ent: np.ndarray, epi: np.ndarray) -> np.ndarray:
        out = np.zeros(len(probs), bool)
        if self.max_prob is not None:
            out |= probs.max(1) < self.max_prob
        if self.entropy is not None:
            out |= ent > self.entropy
        if self.epistemic is not None:
            out |= epi > self.epistemic
        return out

    @classmethod
    def parse(cls, text: str | None) -> "Abstain":
        """``max_prob=0.6,epistemic=0.2`` (``none`` turns abstention off)."""
        if not text:
            return cls()
        if text == "none":
            return cls(None, None, None)
        kw = {k: None for k in RULES}
        for part in text.split(","):
            k, _, v = part.partition("=")
            if k not in RULES:
                raise OptionError("abstain", f"unknown abstention test {k!r} (known: {', '.join(RULES)})")
            try:
                kw[k] = float(v)
            except ValueError:
                raise OptionError("abstain", f"abstention {k} must be a number, got {v!r}") from None
        return cls(**kw)


@dataclass
class StaticModel:
    """A trained static model: kind, classes, the training features' mean and spread, the classifier,
    its abstention, its card and the feature set."""

    kind: str
    classes: list[str]
    mean: np.ndarray
    std: np.ndarray
    clf: object
    abstain: Abstain = field(default_factory=Abstain)
    card: dict = field(default_factory=dict)
    feature_set: str = FEATURE_SET

    def features(self, values: np.ndarray) -> np.ndarray:
        """Standardised pose features of processed-frame rows."""
        return self.features_from_pose(pose_features(values, self.feature_set))

    def features_from_pose(self, x: np.ndarray) -> np.ndarray:
        """Standardise pose features with the training set's mean and spread."""
        return (x - self.mean) / self.std

    def predict_features(self, z: np.ndarray):
        """Standardised pose features -> (probabilities, entropy, epistemic, label per row)."""
        z = np.atleast_2d(z)
        probs, ent, epi = self.clf.predict(z)
        labels = np.array(self.classes, dtype=object)[np.nan_to_num(probs, nan=-1.0).argmax(1)]
        # fail closed: NaN compares false with every threshold, so it must be caught here
        broken = ~(np.isfinite(z).all(1) & np.isfinite(probs).all(1) & np.isfinite(ent) & np.isfinite(epi))
        labels[self.abstain(probs, ent, epi) | broken] = UNKNOWN
        return probs, ent, epi, labels

    def predict(self, values: np.ndarray):
        """Processed-frame rows (N, F) -> (probabilities, entropy, epistemic, labels)."""
        return self.predict_features(self.features(values))


TEMPERATURES = np.round(np.linspace(0.5, 3.0, 26), 2)


def fit_temperature(
    x: np.ndarray,
    labels: list[str],
    users: list[str],
    kind: str,
    seed: int = 0,
    epochs: int | None = None,
    feature_set: str = FEATURE_SET,
) -> tuple[float, dict]:
    """The softmax temperature that makes a model honest about users it never saw.

    The training users are split in two halves; a model trained on each half
    predicts the other, and the temperature of least negative log-likelihood over
    both is kept (a one-parameter fix: it changes how sure the model is, never what
    it says). Costs two extra trainings on half the data each."""
    ua = np.array(users)
    names = sorted(set(users))
    if len(names) < 2:
        raise OptionError("calibrate", "calibration needs recordings of at least two users")
    halves = [np.isin(ua, names[0::2]), np.isin(ua, names[1::2])]
    lab = np.array(labels, dtype=object)
    scores = np.zeros(len(TEMPERATURES))
    for fit_on, judge in ((halves[0], halves[1]), (halves[1], halves[0])):
        m = train(x[fit_on], list(lab[fit_on]), kind, seed, epochs, feature_set=feature_set)
        known = np.array([l in m.classes for l in lab[judge]])
        z = m.features_from_pose(x[judge][known])
        idx = np.array([m.classes.index(l) for l in lab[judge][known]])
        for i, t in enumerate(TEMPERATURES):
            m.clf.temperature = float(t)
            p = m.clf.predict(z)[0]
            scores[i] += -np.log(p[np.arange(len(idx)), idx] + 1e-9).sum()
    best = float(TEMPERATURES[int(np.argmin(scores))])
    return best, {"temperature": best, "split": [names[0::2], names[1::2]]}


def train(
    x: np.ndarray,
    labels: list[str],
    kind: str = "gp",
    seed: int = 0,
    epochs: int | None = None,
    progress=None,
    summary: dict | None = None,
    feature_set: str = FEATURE_SET,
    calibrate_users: list[str] | None = None,
) -> StaticModel:
    """Fit a model on pose features ``x`` (N, F) of ``feature_set`` (unstandardised) and their labels;
    with ``calibrate_users`` (each row's user) also fit its temperature (:func:`fit_temperature`)."""
    classes = sorted(set(labels))
    y = np.array([classes.index(c) for c in labels])
    mean, std = x.mean(0), x.std(0) + 1e-6
    clf = make(kind, x.shape[1], len(classes))
    kw = {"seed": seed, "progress": progress}
    if epochs:
        kw["epochs"] = epochs
    t0 = time.perf_counter()
    losses = clf.fit((x - mean) / std, y, **kw)
    calib = {}
    if calibrate_users is not None:
        clf.temperature, calib = fit_temperature(x, labels, calibrate_users, kind, seed, epochs, feature_set)
    card = {
        "trained_s": round(time.perf_counter() - t0, 2),
        "final_loss": losses[-1] if losses else None,
        "samples": int(len(x)),
        "counts": {c: int((y == i).sum()) for i, c in enumerate(classes)},
        **({"calibration": calib} if calib else {}),
        **(summary or {}),
    }
    return StaticModel(kind, classes, mean, std, clf, Abstain(), card, feature_set)


def save(model: StaticModel, out: str | Path) -> Path:
    """Write the model as safetensors plus a JSON card at ``out``; returns the path written."""
    state = dict(model.clf.state_dict())
    state["norm.mean"] = torch.as_tensor(model.mean)
    state["norm.std"] = torch.as_tensor(model.std)
    card = {
        "format": FORMAT,
        "version": VERSION,
        "model": model.kind,
        "feature_set": model.feature_set,
        "features": list(POSE_SETS.get(model.feature_set).names),
        "classes": model.classes,
        "hyper": getattr(model.clf, "hyper", {}),
        "abstain": model.abstain.__dict__,
        "temperature": float(model.clf.temperature),
        "training": model.card,
    }
    return modelcard.write(out, state, card)


@content_errors()
def load(model_dir: str | Path) -> StaticModel:
    """A saved static model, after every check of :func:`modelcard.read` and of its card's fields."""
    card, state, card_path = modelcard.read(model_dir, FORMAT, VERSION)
    weights = Path(model_dir) / modelcard.WEIGHTS
    fs = card.get("feature_set")
    if not isinstance(fs, str) or fs not in POSE_SETS or card.get("features") != list(POSE_SETS.get(fs).names):
        raise ConfigError(
            f"card.json: the model was trained on features {modelcard.short(fs)} that are not "
            f"this code's ({', '.join(POSE_SETS.names())})",
            str(card_path),
        )
    classes = modelcard.classes(card, card_path)
    kind = card.get("model")
    if kind not in ("gp", "bnn"):
        raise ConfigError(f"card.json: model must be gp or bnn, got {modelcard.short(kind)}", str(card_path))
    n_f = len(POSE_SETS.get(fs).names)
    hyper = card.get("hyper", {})
    ab = card.get("abstain", {})
    if not isinstance(hyper, dict) or not isinstance(ab, dict) or not isinstance(card.get("training", {}), dict):
        raise ConfigError("card.json: hyper, abstain and training must be objects", str(card_path))
    size_key = "inducing" if kind == "gp" else "hidden"
    size = modelcard.number(
        hyper.get(size_key, 64 if kind == "gp" else 50), f"hyper.{size_key}", card_path, lo=1, hi=4096
    )
    if size != int(size):
        raise ConfigError(f"card.json: hyper.{size_key} must be a whole number, got {size:g}", str(card_path))
    temperature = modelcard.number(
        card.get("temperature", 1.0), "temperature", card_path, lo=modelcard.TEMPERATURE[0], hi=modelcard.TEMPERATURE[1]
    )
    rule = Abstain(
        modelcard.number(ab.get("max_prob"), "abstain.max_prob", card_path, lo=0, hi=1, optional=True),
        modelcard.number(ab.get("entropy"), "abstain.entropy", card_path, lo=0, hi=1e3, optional=True),
        modelcard.number(ab.get("epistemic"), "abstain.epistemic", card_path, lo=0, hi=1e3, optional=True),
    )
    if kind == "gp":
        from gesturefsm.recognize.static.learned import GPClassifier

        clf = GPClassifier(n_f, len(classes), inducing=int(size))
    else:
        from gesturefsm.recognize.static.learned import BNNClassifier

        clf = BNNClassifier(n_f, len(classes), hidden=int(size))
    if "norm.mean" not in state or "norm.std" not in state:
        raise ConfigError("the weights lack the feature normalisation (norm.mean, norm.std)", str(weights))
    mean, std = state.pop("norm.mean").double().numpy(), state.pop("norm.std").double().numpy()
    if mean.shape != (n_f,) or std.shape != (n_f,):
        raise ConfigError(
            f"norm.mean and norm.std must have {n_f} values, got {mean.shape} and {std.shape}", str(weights)
        )
    if not (std > 0).all():
        raise ConfigError(
            f"norm.std must be positive: feature {int(np.argmin(std > 0))} has {std.min():g}", str(weights)
        )
    try:
        clf.load_state_dict(state)
    except (RuntimeError, KeyError, ValueError, TypeError) as e:
        raise ConfigError(
            f"the weights do not fit a {kind} model of {len(classes)} classes: {modelcard.short(str(e))}", str(weights)
        ) from None
    clf.temperature = temperature
    return StaticModel(kind, classes, mean, std, clf, rule, card.get("training", {}), fs)


def leave_one_user_out(model: StaticModel, data) -> list[tuple[str, np.ndarray, StaticModel]]:
    """``model``'s recipe (kind, seed, features, calibration, abstention) retrained without each
    user of ``data`` (a :class:`~gesturefsm.recognize.static.data.StaticData`) in turn:
    (user, that user's rows as a mask, the model that never saw them)."""
    out = []
    for u in sorted(set(data.users)):
        te = np.array([x == u for x in data.users])
        m = train(
            data.x[~te],
            [lab for lab, t in zip(data.labels, te) if not t],
            model.kind,
            seed=int(model.card.get("seed", 0)),
            feature_set=model.feature_set,
            calibrate_users=[v for v, t in zip(data.users, te) if not t] if "calibration" in model.card else None,
        )
        m.abstain = model.abstain
        out.append((u, te, m))
    return out
