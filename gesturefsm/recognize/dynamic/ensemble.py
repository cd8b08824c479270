"""An ensemble of dynamic models: exact-DTW nearest neighbours and the landmark network, combined.

The two fail differently on guinevere (README): DTW 1-NN on the thesis's trajectory
channels confuses the ``C_swipe_*`` with the palm swipes, the network gestures that
move alike with another hand orientation. The ensemble asks every member for its
calibrated class probabilities and combines them as a weighted product (a weighted
sum of log-probabilities, each probability floored at ``floor`` so that one member
ruling a class out does not veto the other), then a softmax at a temperature:

    p(c) ∝ exp(sum_i w_i log max(p_i(c), floor) / T),   sum_i w_i = 1.

``unknown`` is said as the members say it: when the combined top probability is under
``min_prob``, when a member's probabilities are not finite (a query that is not
finite), or when a template member finds nothing close (its best distance beyond its
``reject``). The weight and the temperature are chosen by leave-one-user-out on the
training users (:func:`choose_weight`): each user's recordings scored by members
trained on the other users, the weight the most accurate on them (the lower negative
log-likelihood among equals, then the one nearer an even split), the temperature the
one minimising their negative log-likelihood at that weight.

The folder holds each member's own folder (``member_0``, ``member_1``: any dynamic
kind but another ensemble) next to its ``weights.safetensors`` (the member weights)
and ``card.json``, which names each member's folder, format, classes and the SHA-256
of its card, and the landmark set (the network member's). A member replaced or edited
since, members of other gestures, or a landmark set this code does not make is
refused, naming the member.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError, OptionError, content_errors
from gesturefsm.recognize import landmarks, modelcard
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic import net as dynamicnet
from gesturefsm.recognize.dynamic.model import Fold, Prediction
from gesturefsm.recognize.events import UNKNOWN

FORMAT = "gesturefsm-dynamic-ensemble"
# what an ensemble may hold, by card format: templates and networks, never another ensemble
MEMBER_LOADERS = {dynamicmodel.FORMAT: dynamicmodel.load_templates, dynamicnet.FORMAT: dynamicnet.load}
VERSION = 2
# the net member's networks: the weight rule was written and measured with one (with NetOptions'
# three, the inner folds trust the net more and guinevere falls from 92.0% to 90.2%)
NET_MEMBERS = 1
WEIGHT_GRID = tuple(round(float(w), 2) for w in np.linspace(0.0, 1.0, 21))  # the first member's weight


@dataclass
class EnsembleOptions:
    """The combination: one weight a member (summing to 1), the softmax temperature, the floor under a
    member's probability and the top probability under which the answer is ``unknown``."""

    method: str = "ensemble"
    weights: list[float] = field(default_factory=lambda: [0.5, 0.5])
    temperature: float = 1.0
    floor: float = 1e-4
    min_prob: float = 0.5

    def __post_init__(self) -> None:
        if self.method != "ensemble":
            raise OptionError("method", f"EnsembleOptions.method is 'ensemble', got {self.method!r}")
        w = self.weights
        if (
            not isinstance(w, (list, tuple))
            or len(w) < 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= v <= 1.0 for v in w)
            or abs(sum(w) - 1.0) > 1e-6
        ):
            raise OptionError("weight", f"an ensemble needs a weight in [0, 1] a member, summing to 1, got {w!r}")
        self.weights = [float(v) for v in w]
        for name, lo, hi in (("temperature", 1e-3, 1e3), ("floor", 1e-12, 0.1), ("min_prob", 0.0, 1.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                raise OptionError(name, f"must be a number within [{lo:g}, {hi:g}], got {v!r}")


def combine(member_probs: list[np.ndarray], weights, floor: float, temperature: float = 1.0) -> np.ndarray:
    """The weighted sum of the members' floored log-probabilities (N, C) (before the softmax)."""
    z = sum(w * np.log(np.maximum(np.asarray(p, float), floor)) for w, p in zip(weights, member_probs))
    return z / temperature


def softmax(z: np.ndarray) -> np.ndarray:
    """Row-wise softmax of scores ``z`` (N, C); a row that is not finite stays NaN."""
    z = z - z.max(-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(-1, keepdims=True)


@dataclass
class EnsembleModel:
    """Dynamic models of the same gestures combined (:func:`combine`); answers like any dynamic model
    (``classes``, ``predict(tracks) -> Prediction``)."""

    opts: EnsembleOptions
    classes: list[str]
    members: list  # DynamicModel / NetModel, each of these classes
    card: dict = field(default_factory=dict)

    @property
    def member_methods(self) -> list[str]:
        """Each member's method (``knn``, ``net``, ...)."""
        return [m.opts.method for m in self.members]

    def member_predictions(self, tracks) -> list[Prediction]:
        """Each member's :class:`Prediction` of ``tracks``, columns in this model's class order; a member
        of weight 0 is not asked (its answer would be multiplied by nothing): uniform, in no time."""
        out = []
        for m, w in zip(self.members, self.opts.weights):
            if w == 0.0:
                n, c = len(tracks), len(self.classes)
                out.append(Prediction(np.full((n, c), 1.0 / c), [UNKNOWN] * n, np.zeros(n), 0.0))
            else:
                out.append(_aligned(m, m.predict(tracks), self.classes))
        return out

    def _answer(self, preds: list[Prediction], ms: float) -> Prediction:
        """The combined :class:`Prediction` from the members'."""
        o = self.opts
        probs = softmax(combine([p.probs for p in preds], o.weights, o.floor, o.temperature))
        far = np.zeros(len(probs), bool)
        for m, p in zip(self.members, preds):
            far |= np.asarray(p.best, float) > getattr(m, "reject", np.inf)  # a template member: nothing close
        labels = [
            UNKNOWN if (not np.isfinite(p).all() or p.max() < o.min_prob or f) else self.classes[int(p.argmax())]
            for p, f in zip(probs, far)
        ]
        best = -np.log(np.where(np.isfinite(probs).all(1), probs.max(1), np.nan) + 1e-12)
        runs = sum(p.dtw_runs for p in preds)
        return Prediction(probs, labels, best, ms, runs)

    def predict(self, tracks) -> Prediction:
        """A :class:`Prediction` for each track; ``ms_per_query`` is the members' own times a track (each
        as it times itself: the net's one-off folding is outside) plus the combination's."""
        tracks = list(tracks)
        preds = self.member_predictions(tracks)
        t0 = time.perf_counter()
        out = self._answer(preds, 0.0)
        out.ms_per_query = sum(p.ms_per_query for p in preds) + (time.perf_counter() - t0) * 1000 / max(len(tracks), 1)
        return out


def _aligned(model, pred: Prediction, classes: list[str]) -> Prediction:
    """``pred`` with its probability columns in ``classes``' order (a class the member lacks: 0)."""
    if list(model.classes) == list(classes):
        return pred
    probs = np.zeros((len(pred.probs), len(classes)))
    for j, c in enumerate(model.classes):
        if c in classes:
            probs[:, classes.index(c)] = pred.probs[:, j]
    return Prediction(probs, pred.labels, pred.best, pred.ms_per_query, pred.dtw_runs)


# -- choosing the weight -----------------------------------------------------------
@dataclass
class Choice:
    """The chosen first-member weight and temperature, with every candidate's held-out accuracy and
    negative log-likelihood (``table``: weight -> [accuracy, nll])."""

    weight: float
    temperature: float
    accuracy: float
    table: dict


def choose_weight(p_first: np.ndarray, p_second: np.ndarray, truth: np.ndarray, floor: float = 1e-4) -> Choice:
    """The rule (written before any run): for each first-member weight w in :data:`WEIGHT_GRID` (0 is
    the second member alone, 1 the first alone), the held-out top-class accuracy of
    ``combine([p_first, p_second], [w, 1 - w])`` and its negative log-likelihood at its own fitted
    temperature; the most accurate w wins, then the lower negative log-likelihood, then the w nearer
    0.5; the temperature is the one fitted at that w."""
    truth = np.asarray(truth)
    rows = []
    for w in WEIGHT_GRID:
        z = combine([p_first, p_second], [w, 1.0 - w], floor)
        t = dynamicnet.fit_temperature(z, truth)
        rows.append((w, float((z.argmax(1) == truth).mean()), dynamicnet.nll(z / t, truth), t))
    w, acc, _, t = min(rows, key=lambda r: (-r[1], round(r[2], 9), abs(r[0] - 0.5)))
    return Choice(w, t, acc, {f"{r[0]:.2f}": [round(r[1], 4), round(r[2], 4)] for r in rows})


# -- training ----------------------------------------------------------------------
def _train_members(tracks, labels, users, knn_opts, net_opts, progress=None, knn_spec=None) -> list:
    return [
        dynamicmodel.train(tracks, labels, users, knn_spec, knn_opts),
        dynamicnet.train(tracks, labels, users, net_opts, progress=progress),
    ]


def heldout_probabilities(tracks, labels, users, knn_opts=None, net_opts=None, log=None, knn_spec=None):
    """Each user's recordings scored by the two members (kNN, net) trained on the other users, as they
    train for the ensemble (calibrated): (kNN probabilities, net probabilities, truth, users), columns
    in the sorted classes' order."""
    classes = sorted(set(labels))
    users = list(users)
    pk, pn, truth, who = [], [], [], []
    for u in sorted(set(users)):
        tr = [i for i, x in enumerate(users) if x != u]
        te = [i for i, x in enumerate(users) if x == u]
        sub = [tracks[i] for i in tr], [labels[i] for i in tr], [users[i] for i in tr]
        if len(set(sub[1])) < 2:
            continue
        knn, net = _train_members(*sub, knn_opts, net_opts, knn_spec=knn_spec)
        q = [tracks[i] for i in te]
        pk.append(_aligned(knn, knn.predict(q), classes).probs)
        pn.append(_aligned(net, net.predict(q), classes).probs)
        truth += [classes.index(labels[i]) for i in te]
        who += [u] * len(te)
        if log:
            log(f"  held-out user {u}: members trained on {len(tr)} recordings of the others")
    if not pk:
        raise OptionError("weight", "choosing the weight needs at least two users with two gestures each")
    return np.vstack(pk), np.vstack(pn), np.array(truth), who


def train(
    tracks,
    labels: list[str],
    users: list[str],
    knn_opts=None,
    net_opts=None,
    weight: float | None = None,
    min_prob: float = 0.5,
    summary: dict | None = None,
    progress=None,
    log=None,
    knn_spec=None,
) -> EnsembleModel:
    """Train a kNN (exact DTW) member and a landmark-network member on the same recordings and combine
    them; ``weight`` is the kNN member's (the net's is 1 - weight), or ``None``: chosen with the
    temperature by :func:`choose_weight` on leave-one-user-out over ``users`` (every member trained
    once a user more: the net's training dominates). ``knn_spec``: the kNN member's trajectory channels
    (default: TrajectorySpec's)."""
    knn_opts = knn_opts or dynamicmodel.Options()
    net_opts = net_opts or dynamicnet.NetOptions(pose=True)
    classes = sorted(set(labels))
    if len(classes) < 2:
        raise OptionError("data", f"a dynamic model needs at least two gestures, got {classes}")
    t0 = time.perf_counter()
    calib = {}
    floor = EnsembleOptions().floor
    if weight is None:
        if len(set(users)) < 2:
            raise OptionError("weight", "choosing the weight needs at least two users (leave-one-user-out): give one")
        pk, pn, truth, _ = heldout_probabilities(tracks, labels, users, knn_opts, net_opts, log, knn_spec)
        c = choose_weight(pk, pn, truth, floor)
        weight, temperature = c.weight, c.temperature
        calib = {
            "rule": "leave-one-user-out; most accurate weight, then lower NLL, then nearer 0.5",
            "heldout_queries": int(len(truth)),
            "heldout_accuracy": round(c.accuracy, 4),
            "heldout_accuracy_knn": round(float((pk.argmax(1) == truth).mean()), 4),
            "heldout_accuracy_net": round(float((pn.argmax(1) == truth).mean()), 4),
            "weight": weight,
            "temperature": temperature,
            "table": c.table,
        }
    else:
        temperature = 1.0
        calib = {"weight": float(weight), "temperature": temperature, "given": True}
    opts = EnsembleOptions(weights=[float(weight), 1.0 - float(weight)], temperature=temperature, min_prob=min_prob)
    members = _train_members(tracks, labels, users, knn_opts, net_opts, progress, knn_spec)
    card = {
        "trained_s": round(time.perf_counter() - t0, 2),
        "samples": len(tracks),
        "users": sorted(set(users)),
        "counts": {c: list(labels).count(c) for c in classes},
        "calibration": calib,
        **(summary or {}),
    }
    return EnsembleModel(opts, classes, members, card)


def leave_one_user_out(data, model: EnsembleModel) -> list[Fold]:
    """Without each user in turn: the members retrained with their options and combined with this
    model's weights and temperature (not chosen again), predicting that user's recordings."""
    out = []
    for u in sorted(set(data.users)):
        tr = [i for i, x in enumerate(data.users) if x != u]
        te = [i for i, x in enumerate(data.users) if x == u]
        part = data.subset(tr)
        members = []
        for m in model.members:
            if isinstance(m, dynamicnet.NetModel):
                members.append(dynamicnet.train(part.tracks, part.labels, part.users, m.opts))
            else:
                members.append(dynamicmodel.train(part.tracks, part.labels, part.users, m.spec, m.opts))
        fold = EnsembleModel(model.opts, sorted(set(part.labels)), members)
        out.append(Fold(u, te, fold, fold.predict([data.tracks[i] for i in te])))
    return out


# -- files -------------------------------------------------------------------------
def _member_dir(i: int) -> str:
    return f"member_{i}"


def _save_member(m, out: Path) -> None:
    if isinstance(m, dynamicnet.NetModel):
        dynamicnet.save(m, out)
    elif isinstance(m, dynamicmodel.DynamicModel):
        dynamicmodel.save(m, out)
    else:
        raise TypeError(f"no saved form for an ensemble member of type {type(m).__name__}")


def save(model: EnsembleModel, out: str | Path) -> Path:
    """Write the ensemble folder: each member's folder inside it, then weights.safetensors (the member
    weights) and card.json (the members' folders, formats, classes and card checksums)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    members = []
    for i, m in enumerate(model.members):
        d = out / _member_dir(i)
        _save_member(m, d)
        mc = modelcard.format_of(d), _card_sha(d)
        members.append({"dir": d.name, "format": mc[0], "method": m.opts.method, "card_sha256": mc[1]})
    state = {"member_weights": np.asarray(model.opts.weights, np.float64)}
    card = {
        "format": FORMAT,
        "version": VERSION,
        "classes": model.classes,
        "landmarks": landmarks.describe(),
        "options": asdict(model.opts),
        "members": members,
        "training": model.card,
    }
    return modelcard.write(out, state, card)


def _card_sha(member_dir: Path) -> str | None:
    from gesturefsm import jsonio

    card = jsonio.read_json(member_dir / modelcard.CARD, ConfigError, modelcard.MAX_CARD_BYTES, what=modelcard.CARD)
    return card.get("card_sha256") if isinstance(card, dict) else None


@content_errors()
def load(model_dir: str | Path) -> EnsembleModel:
    """A saved ensemble; refused, naming the member, when a member folder is missing, replaced or edited
    since (its card's checksum), of another kind or other gestures than the card says, or when the
    card's landmark set is not the one this code makes."""
    d = Path(model_dir)
    card, state, card_path = modelcard.read(d, FORMAT, VERSION)
    where = str(card_path)
    classes = modelcard.classes(card, card_path)
    landmarks.check_card(card.get("landmarks"), where, made="made for", redo="retrain the ensemble")
    try:
        opts = EnsembleOptions(**card["options"])
    except ConfigError as e:
        raise ConfigError(f"card.json: {e}", where) from None
    except (KeyError, TypeError) as e:
        raise ConfigError(f"card.json: missing or bad options {modelcard.short(str(e))}", where) from None
    listed = card.get("members")
    if not isinstance(listed, list) or len(listed) != len(opts.weights):
        raise ConfigError(
            f"card.json: members must list one folder a weight ({len(opts.weights)}), got {modelcard.short(listed)}",
            where,
        )
    w = state.get("member_weights")
    if w is None or w.shape != (len(opts.weights),) or not np.allclose(w.double().numpy(), opts.weights):
        raise ConfigError("member_weights do not match the card's weights", str(d / modelcard.WEIGHTS))
    members = []
    for i, entry in enumerate(listed):
        if not isinstance(entry, dict) or entry.get("dir") != _member_dir(i):
            raise ConfigError(f"card.json: member {i} must be the folder {_member_dir(i)!r}, got {entry!r}", where)
        md = d / entry["dir"]
        fmt = modelcard.format_of(md)
        if fmt == FORMAT:
            raise ConfigError(f"member {entry['dir']}: an ensemble cannot hold another ensemble", where)
        if fmt != entry.get("format"):
            raise ConfigError(
                f"member {entry['dir']}: the card lists a {entry.get('format')!r} model, the folder holds "
                f"{fmt!r}; save the ensemble again",
                where,
            )
        if _card_sha(md) != entry.get("card_sha256"):
            raise ConfigError(
                f"member {entry['dir']}: its card.json changed since the ensemble was saved (card_sha256 "
                "differs): the members must be the ones the weights were chosen for; train the ensemble again",
                where,
            )
        try:
            # a folder of no member kind is refused as the templates' loader refuses it: its format named
            m = MEMBER_LOADERS.get(fmt, dynamicmodel.load_templates)(md)
        except ConfigError as e:
            raise ConfigError(f"member {entry['dir']}: {e}", where) from None
        if list(m.classes) != classes:
            raise ConfigError(
                f"member {entry['dir']} knows the gestures {', '.join(m.classes)}, the ensemble "
                f"{', '.join(classes)}: members must share one gesture set",
                where,
            )
        members.append(m)
    training = card.get("training", {})
    return EnsembleModel(opts, classes, members, training if isinstance(training, dict) else {})
