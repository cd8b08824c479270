"""A trained dynamic-gesture recognizer: templates or ProMPs, a distance, calibrated probabilities.

Methods (thesis 6.4.3, tables 6.6-6.7, plus the ProMP likelihood it did not use):
- ``knn``: each with each, the k nearest training recordings (method 1);
- ``sample``: one random training recording per class (method 2);
- ``promp-mean``: the mean trajectory of each class's ProMP (method 3);
- ``promp``: the log-likelihood of the trajectory's weights under each class's ProMP.
Distances for the template methods: ``dtw`` (exact, banded), ``fastdtw``, ``euclidean``.

Class scores become probabilities in two parts, both fitted, like the ``unknown``
threshold, on held-out users of the training set (each training user in turn
against the others; with one user, held-out recordings): the top class's
probability is a logistic function of its relative margin, log((d2 - d1) / d1),
and the rest is shared by a softmax with a fitted temperature. A margin transfers
from the held-out users (fewer templates) to a new user where a temperature over
raw distances did not: ECE on guinevere 0.21 with the temperature alone, 0.075
with the margin (bench/dynamic_methods.py). ``unknown`` is said
when the top probability is under ``min_prob`` or when nothing is close: the best
distance is beyond what ``reject_quantile`` of correctly recognised held-out
recordings needed (for ``promp``: the log-likelihood below theirs).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError, OptionError, content_errors
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.dynamic import dtw
from gesturefsm.recognize.events import UNKNOWN
from gesturefsm.recognize.dynamic.promp import ProMPSet
from gesturefsm.recognize.dynamic.trajectory import Track, TrajectorySpec
from gesturefsm.registry import Registry, did_you_mean

MAX_K = 1000  # neighbours a vote may take: more than any training set here has templates of a class
FORMAT = "gesturefsm-dynamic-model"
VERSION = 2  # 2: the card is sealed (card_sha256); version 1 cards are refused with why
DISTANCES = dtw.DISTANCES
VOTES = ("mean", "harmonic")


@dataclass(frozen=True)
class Method:
    """How a dynamic model keeps its classes: ``templates(series, y, n_classes, promps, rng)`` ->
    (templates, their classes) compared by a distance, or None when the ProMPs' likelihood
    scores a query instead."""

    name: str
    uses_promps: bool
    templates: object = None


METHODS: Registry[Method] = Registry("method")
METHODS.register("knn", Method("knn", False, lambda series, y, n, promps, rng: (series, y)))
METHODS.register(
    "sample",
    Method(
        "sample",
        False,
        lambda series, y, n, promps, rng: (
            series[[rng.choice(np.flatnonzero(y == j)) for j in range(n)]],
            np.arange(n),
        ),
    ),
)
METHODS.register(
    "promp-mean",
    Method("promp-mean", True, lambda series, y, n, promps, rng: (promps.mean_trajectories(), np.arange(n))),
)
METHODS.register("promp", Method("promp", True))


@dataclass
class Options:
    """What to train; the defaults are the measured best (bench/dynamic_methods.py)."""

    method: str = "knn"
    distance: str = "dtw"
    k: int = 1
    vote: str = "mean"  # a class's k nearest distances: their mean, or harmonic (the nearest weigh most)
    band: float = 0.1  # Sakoe-Chiba half-width, fraction of the length
    downsample: int = 2  # template methods compare every n-th sample (100 -> 50)
    basis: int = 12  # ProMP basis functions
    pool: float = 1.0  # ProMP: share of the pooled covariance
    shrink: float = 0.3  # ProMP: shrinkage towards the diagonal
    min_prob: float = 0.5
    reject_quantile: float = 0.99
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise OptionError("method", METHODS.unknown_message(self.method))
        if self.vote not in VOTES:
            raise OptionError(
                "vote", f"must be one of {', '.join(VOTES)}, got {self.vote!r}{did_you_mean(self.vote, VOTES)}"
            )
        if self.distance not in DISTANCES:
            raise OptionError("distance", DISTANCES.unknown_message(self.distance))
        for name in ("k", "downsample", "basis", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                raise OptionError(name, f"must be a whole number, got {v!r}")
        if self.k < 1 or self.downsample < 1 or self.basis < 1:
            raise OptionError("k", "k, downsample and basis must be at least 1")
        for name, hi in (("k", MAX_K), ("downsample", 100), ("basis", 100)):
            if getattr(self, name) > hi:  # a k of 1e9 asked for 16 GB of neighbours
                raise OptionError(name, f"must be at most {hi}, got {getattr(self, name)}")
        for name in ("band", "pool", "shrink", "min_prob", "reject_quantile"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
                raise OptionError(name, f"must be a number within [0, 1], got {v!r}")


@dataclass
class Prediction:
    """Predictions for N queries: class probabilities (N, C), labels (a class or unknown), best
    distances (N,), the time per query (ms) and the mean exact DTWs a query took."""

    probs: np.ndarray  # (N, C)
    labels: list[str]  # class or unknown
    best: np.ndarray  # (N,) best distance (template methods) or -log-likelihood (promp)
    ms_per_query: float
    dtw_runs: float = 0.0  # mean exact DTWs per query after pruning (knn + dtw)


@dataclass
class DynamicModel:
    """A trained dynamic model: the trajectory spec, options, classes, templates or ProMPs, and the
    calibration (temperature, margin fit, reject threshold) with the training card."""

    spec: TrajectorySpec
    opts: Options
    classes: list[str]
    templates: np.ndarray  # (N, L', D) compared series (template methods)
    template_class: np.ndarray  # (N,) class index
    promps: ProMPSet | None = None
    temperature: float = 1.0
    margin_fit: tuple[float, float] | None = None  # (a, b): p(top right) = sigmoid(a * margin + b)
    reject: float = np.inf  # best distance (or -log-likelihood) beyond this: unknown
    card: dict = field(default_factory=dict)
    _index: dtw.TemplateIndex | None = field(default=None, init=False, repr=False, compare=False)

    # -- scoring ---------------------------------------------------------------
    def series(self, track: Track) -> np.ndarray:
        """The compared series (L, D) of a track, as the model's trajectory spec makes it."""
        return self.spec.series(track)

    def _compare(self, s: np.ndarray) -> np.ndarray:
        return s[:: self.opts.downsample]

    def index(self) -> dtw.TemplateIndex:
        """The templates made ready for exact nearest-neighbour queries (built once, on first use)."""
        if self._index is None or self._index.source is not self.templates:  # templates swapped: rebuild
            self._index = dtw.TemplateIndex(self.templates, self.opts.band)
        return self._index

    def class_distances(self, series: np.ndarray) -> tuple[np.ndarray, int]:
        """One query's badness per class (lower is better) and how many DTWs it took."""
        o, c = self.opts, len(self.classes)
        if METHODS.get(o.method).templates is None:
            return -self.promps.log_likelihood(series[None])[0], 0
        q = self._compare(series)
        runs = len(self.templates)
        if o.method == "knn" and o.distance == "dtw":
            want = min(len(self.templates), max(3 * o.k, 8))
            idx, d, runs = self.index().nearest(q, want)
        else:
            idx = np.arange(len(self.templates))
            d = DISTANCES.get(o.distance)(q, self.templates, o.band)
        fill = d.max() if len(d) else np.inf  # a class not among the nearest is at least this far
        out = np.full(c, fill)
        cls = self.template_class[idx]
        for j in range(c):
            dj = np.sort(d[cls == j])[: o.k]
            if len(dj):
                dj = np.concatenate([dj, np.full(o.k - len(dj), fill)])
                out[j] = dj.mean() if o.vote == "mean" else len(dj) / (1.0 / np.maximum(dj, 1e-12)).sum()
        return out, runs

    def probabilities(self, bad: np.ndarray) -> np.ndarray:
        """Class probabilities (N, C) from badness (N, C): a softmax at the temperature, the top
        class's share then set from the calibrated margin fit (when there is one)."""
        z = -(bad - bad.min(-1, keepdims=True)) / self.temperature
        e = np.exp(z)
        p = e / e.sum(-1, keepdims=True)
        if self.margin_fit is None or bad.shape[-1] < 2:
            return p
        a, b = self.margin_fit
        top = 1.0 / (1.0 + np.exp(-(a * margin(bad, self.opts.method) + b)))
        k = p.argmax(-1)
        rows = np.arange(len(p))
        rest = p.copy()
        rest[rows, k] = 0.0
        total = np.maximum(rest.sum(-1), 1e-12)
        # the nearest class stays the most probable: at least as sure as its runner-up would get
        second = rest.max(-1)
        top = np.maximum(top, second / (total + second) + 1e-9)
        rest *= ((1.0 - top) / total)[:, None]
        rest[rows, k] = top
        return rest

    def predict_series(self, series: list[np.ndarray] | np.ndarray) -> Prediction:
        """A :class:`Prediction` for each series; a series that is not finite is ``unknown``."""
        t0 = time.perf_counter()
        bads, runs = [], 0
        for s in series:
            s = np.asarray(s, float)
            if not np.isfinite(s).all():  # fail closed: no distance to a NaN means anything
                bads.append(np.full(len(self.classes), np.nan))
                continue
            b, r = self.class_distances(s)
            bads.append(b)
            runs += r
        ms = (time.perf_counter() - t0) * 1000 / max(len(bads), 1)
        bad = np.array(bads).reshape(len(bads), len(self.classes))
        probs = self.probabilities(bad)
        best = bad.min(1)
        # NaN compares false with every threshold: a row that is not finite is unknown outright
        labels = [
            UNKNOWN
            if (not np.isfinite(p).all() or not np.isfinite(b) or p.max() < self.opts.min_prob or b > self.reject)
            else self.classes[int(p.argmax())]
            for p, b in zip(probs, best)
        ]
        return Prediction(probs, labels, best, ms, runs / max(len(bads), 1))

    def predict(self, tracks: list[Track]) -> Prediction:
        """A :class:`Prediction` for each track."""
        return self.predict_series([self.series(t) for t in tracks])


# -- training --------------------------------------------------------------------
def _build(
    series: np.ndarray, y: np.ndarray, classes: list[str], spec: TrajectorySpec, o: Options, rng: np.random.Generator
) -> DynamicModel:
    """The uncalibrated model: templates and/or ProMPs."""
    method = METHODS.get(o.method)
    promps = None
    if method.uses_promps:
        promps = ProMPSet.fit(series, [classes[i] for i in y], o.basis, pool=o.pool, shrink=o.shrink)
    if method.templates is not None:
        templates, tcls = method.templates(series, y, len(classes), promps, rng)
        templates = templates[:, :: o.downsample]
    else:
        templates, tcls = np.zeros((0, 1, series.shape[2])), np.zeros(0, int)
    return DynamicModel(spec, o, classes, np.ascontiguousarray(templates), tcls, promps)


def _heldout_scores(series, y, users, classes, spec, o, rng, max_queries: int = 400):
    """Class badness of training recordings scored by models built without their user
    (without their fold when there is one user): what a new user will look like."""
    users = np.asarray(users)
    groups = users if len(set(users)) > 1 else np.arange(len(y)) % 4
    order = rng.permutation(len(y))[:max_queries]
    bads, truth = [], []
    for g in np.unique(groups[order]):
        train = groups != g
        if len(set(y[train])) < len(classes):
            continue
        m = _build(series[train], y[train], classes, spec, o, rng)
        for i in order[groups[order] == g]:
            bads.append(m.class_distances(series[i])[0])
            truth.append(y[i])
    return np.array(bads), np.array(truth)


def margin(bad: np.ndarray, method: str) -> np.ndarray:
    """How far the best class is ahead of the second: log of the gap relative to the best distance
    (for ``promp``, whose scores are minus log-likelihoods, the log of the gap itself)."""
    s = np.sort(np.atleast_2d(bad), axis=-1)
    gap = np.maximum(s[:, 1] - s[:, 0], 0.0)
    if METHODS.get(method).templates is not None:  # distances, not likelihoods
        gap = gap / np.maximum(s[:, 0], 1e-9)
    return np.log(gap + 1e-6)


def _fit_margin(bad: np.ndarray, truth: np.ndarray, method: str) -> tuple[float, float]:
    """Logistic regression of 'the top class is right' on the margin (Newton steps, two parameters)."""
    m = margin(bad, method)
    right = (bad.argmin(1) == truth).astype(float)
    if right.min() == right.max():  # all right or all wrong: nothing to fit a slope to
        p = np.clip(right.mean(), 0.02, 0.98)
        return 0.0, float(np.log(p / (1 - p)))
    x = np.column_stack([m, np.ones_like(m)])
    w = np.zeros(2)
    for _ in range(50):
        p = 1.0 / (1.0 + np.exp(-(x @ w)))
        g = x.T @ (p - right) + 1e-3 * w
        h = (x * (p * (1 - p))[:, None]).T @ x + 1e-3 * np.eye(2)
        step = np.linalg.solve(h, g)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    return float(w[0]), float(w[1])


def _fit_temperature(bad: np.ndarray, truth: np.ndarray) -> float:
    spread = float(np.median(np.abs(bad - bad.min(1, keepdims=True)).mean(1))) or 1.0
    grid = spread * np.logspace(-2.5, 1.5, 81)
    best, best_t = np.inf, spread
    for t in grid:
        z = -(bad - bad.min(1, keepdims=True)) / t
        logp = z - np.log(np.exp(z).sum(1, keepdims=True))
        nll = -logp[np.arange(len(truth)), truth].mean()
        if nll < best:
            best, best_t = nll, float(t)
    return best_t


def train(
    tracks: list[Track],
    labels: list[str],
    users: list[str],
    spec: TrajectorySpec | None = None,
    opts: Options | None = None,
    summary: dict | None = None,
) -> DynamicModel:
    """Train a dynamic model on tracks with their labels and users; the calibration is fitted on
    held-out users' scores. Fewer than two gestures: :class:`OptionError`."""
    spec, o = spec or TrajectorySpec(), opts or Options()
    classes = sorted(set(labels))
    if len(classes) < 2:
        raise OptionError("data", f"a dynamic model needs at least two gestures, got {classes}")
    rng = np.random.default_rng(o.seed)
    t0 = time.perf_counter()
    series = np.array([spec.series(t) for t in tracks])
    y = np.array([classes.index(c) for c in labels])
    bad, truth = _heldout_scores(series, y, users, classes, spec, o, rng)
    model = _build(series, y, classes, spec, o, rng)
    calib = {"heldout_queries": int(len(truth))}
    if len(truth):
        model.temperature = _fit_temperature(bad, truth)
        model.margin_fit = _fit_margin(bad, truth, o.method)
        right = bad.argmin(1) == truth
        best_right = bad.min(1)[right]
        if len(best_right):
            model.reject = float(np.quantile(best_right, o.reject_quantile))
        calib.update(
            heldout_accuracy=round(float(right.mean()), 4),
            temperature=model.temperature,
            margin_fit=list(model.margin_fit),
            reject=model.reject,
        )
    model.card = {
        "trained_s": round(time.perf_counter() - t0, 2),
        "samples": len(tracks),
        "users": sorted(set(users)),
        "counts": {c: labels.count(c) for c in classes},
        "calibration": calib,
        **(summary or {}),
    }
    return model


@dataclass
class Fold:
    """One held-out user: the indices of their recordings, the model trained without them, its prediction."""

    user: str
    test: list[int]  # indices of the held-out user's recordings
    model: DynamicModel
    prediction: Prediction


def leave_one_user_out(
    data, spec: TrajectorySpec | None = None, opts: Options | None = None, max_queries: int | None = None
) -> list[Fold]:
    """Train without each user in turn and predict that user's recordings (``max_queries``: only
    that many of them, evenly spread, for slow distances)."""
    out = []
    for u in sorted(set(data.users)):
        tr = [i for i, x in enumerate(data.users) if x != u]
        te = [i for i, x in enumerate(data.users) if x == u]
        if max_queries:
            te = [te[k] for k in np.linspace(0, len(te) - 1, max_queries).astype(int)]
        part = data.subset(tr)
        m = train(part.tracks, part.labels, part.users, spec, opts)
        out.append(Fold(u, te, m, m.predict([data.tracks[i] for i in te])))
    return out


# -- files -----------------------------------------------------------------------
def save(model: DynamicModel, out: str | Path) -> Path:
    """Write the model as safetensors plus a JSON card at ``out``; returns the path written."""
    state = {"templates": model.templates.astype(np.float64), "template_class": model.template_class.astype(np.int64)}
    if model.promps is not None:
        state["promp.means"] = np.array([p.mean for p in model.promps.promps])
        state["promp.covs"] = np.array([p.cov for p in model.promps.promps])
    card = {
        "format": FORMAT,
        "version": VERSION,
        "trajectory": model.spec.as_dict(),
        "options": model.opts.__dict__,
        "classes": model.classes,
        "temperature": model.temperature,
        "margin_fit": list(model.margin_fit) if model.margin_fit is not None else None,
        "reject": model.reject if np.isfinite(model.reject) else None,
        "training": model.card,
    }
    return modelcard.write(out, state, card)


@content_errors()
def load_templates(model_dir: str | Path) -> DynamicModel:
    """A saved template / ProMP model, after every check of :func:`modelcard.read` and of its card's fields."""
    card, state, card_path = modelcard.read(model_dir, FORMAT, VERSION)
    weights = Path(model_dir) / modelcard.WEIGHTS
    try:
        spec = TrajectorySpec.from_dict(card["trajectory"])
        if (
            not 2 <= spec.length <= 10_000
            or not np.isfinite(spec.scale_m)
            or spec.scale_m <= 0
            or not np.isfinite(list(spec.channels.values())).all()
            or spec.width < 1
        ):
            raise ValueError("trajectory: length, scale_m or a channel weight out of range")
        opts = Options(**card["options"])
    except ConfigError as e:  # an option error names the option: in a card, that is its key
        raise ConfigError(f"card.json: {e}", str(card_path)) from None
    except (KeyError, TypeError, ValueError, AttributeError, OverflowError) as e:
        raise ConfigError(f"card.json: missing or bad field {modelcard.short(str(e))}", str(card_path)) from None
    classes = modelcard.classes(card, card_path)
    temperature = modelcard.number(
        card.get("temperature"), "temperature", card_path, lo=modelcard.TEMPERATURE[0], hi=modelcard.TEMPERATURE[1]
    )
    mf = card.get("margin_fit")
    if mf is not None and (not isinstance(mf, list) or len(mf) != 2):
        raise ConfigError(f"card.json: margin_fit must be [a, b] or null, got {modelcard.short(mf)}", str(card_path))
    margin_fit = (
        None
        if mf is None
        else tuple(
            modelcard.number(v, "margin_fit", card_path, lo=-modelcard.MARGIN_FIT, hi=modelcard.MARGIN_FIT) for v in mf
        )
    )
    reject = modelcard.number(card.get("reject"), "reject", card_path, lo=0.0, hi=modelcard.REJECT, optional=True)
    if "templates" not in state or "template_class" not in state:
        raise ConfigError("the weights lack templates or template_class", str(weights))
    templates = state["templates"].double().numpy()
    tcls = state["template_class"].numpy()
    if templates.ndim != 3 or (len(templates) and templates.shape[2] != spec.width):
        raise ConfigError(
            f"templates of shape {tuple(templates.shape)} do not fit trajectories of {spec.width} channels",
            str(weights),
        )
    if tcls.shape != (len(templates),) or (len(tcls) and (tcls.min() < 0 or tcls.max() >= len(classes))):
        raise ConfigError(
            f"template_class must give each of the {len(templates)} templates one of the {len(classes)} classes",
            str(weights),
        )
    promps = None
    if "promp.means" in state:
        try:
            promps = ProMPSet.from_params(
                classes,
                state["promp.means"].double().numpy(),
                state["promp.covs"].double().numpy(),
                spec.length,
                opts.basis,
                1e-6,
            )
        except (KeyError, ValueError, IndexError, np.linalg.LinAlgError) as e:
            raise ConfigError(f"the ProMP weights are not usable: {modelcard.short(str(e))}", str(weights)) from None
    if METHODS.get(opts.method).uses_promps and promps is None:
        raise ConfigError(f"card.json: method {opts.method} needs ProMP weights the weights file lacks", str(card_path))
    training = card.get("training", {})
    return DynamicModel(
        spec,
        opts,
        classes,
        templates,
        tcls,
        promps,
        temperature,
        margin_fit,
        np.inf if reject is None else reject,
        training if isinstance(training, dict) else {},
    )
