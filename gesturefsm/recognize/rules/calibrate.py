"""Thresholds chosen on labelled frames: for a dataset of people, or one person's calibration.

A gesture file's thresholds (``min_confidence``, the open / touch latches, every ``when``)
are chosen by coordinate descent on independent frames, each frame judged on its own:
what a latch with no history shows. The objective is the figures that matter in the
loop at once: accuracy, less how far false grabs / points (frames of poses that should
select nothing) exceed 1%, and how far open_hand and grab recall fall short of 95% and
90% (an open hand read as none cannot let go of a box; a fist read as none drops it).

A *guard* keeps what must not get worse: frames of textbook poses (the synthetic hand's,
:func:`synthetic_guard`) judged as a stream, where the latches' hysteresis could leave
each one; a candidate that reads any guard pose worse than the starting file is refused.

:func:`calibrate` is the per-person use: starting from a shipped file, thresholds may
move only a little (``reach``) and only for a gain of more than one frame, so a few
recorded frames of each pose (the dashboard's record page, ``gesturefsm calibrate``)
tune the file to that person's hands without fitting their noise.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.hand.features import I_CONF
from gesturefsm.recognize.rules.deterministic import StaticRules
from gesturefsm.recognize.rules.gestureset import parse_gestures
from gesturefsm.recognize.rules.tune import _grid, get_value, label, set_value, thresholds

MIN_CONFIDENCE_FLOOR = 0.1  # below this a tracked hand is noise: the rules must be able to say unknown


@dataclass(frozen=True)
class Objective:
    """What a threshold search maximises: accuracy, less ``weight`` times what the goals miss by."""

    false_goal: float = 0.01  # at most this share of none frames may fire each of ``false_gestures``
    false_gestures: tuple[str, ...] = ("grab", "point")
    recall_goals: dict[str, float] = field(default_factory=lambda: {"open_hand": 0.95, "grab": 0.90})
    weight: float = 2.0

    def __call__(self, s: dict) -> float:
        """The objective of one set of :func:`scores`."""
        miss = sum(max(0.0, s[f"false_{g}"] - self.false_goal) for g in self.false_gestures)
        miss += sum(max(0.0, goal - (s.get(f"recall_{g}") or 0.0)) for g, goal in self.recall_goals.items())
        return s["accuracy"] - self.weight * miss


def scores(pred: np.ndarray, truth: np.ndarray) -> dict:
    """Frame accuracy, recall of each gesture, false fires of each on ``none`` frames, unknown share."""
    none = truth == "none"
    out: dict = {"accuracy": float((pred == truth).mean()) if len(truth) else 0.0}
    out["unknown"] = float((pred == "unknown").mean()) if len(truth) else 0.0
    for g in sorted(set(truth) | set(pred)):
        if g in ("none", "unknown"):
            continue
        has = truth == g
        out[f"recall_{g}"] = float((pred[has] == g).mean()) if has.any() else None
        out[f"false_{g}"] = float((pred[none] == g).mean()) if none.any() else 0.0
    for g in ("grab", "point", "pinch", "open_hand"):  # the loop's gestures: always reported
        out.setdefault(f"false_{g}", 0.0)
        out.setdefault(f"recall_{g}", None)
    return out


def predict(raw: dict, x: np.ndarray, file: str = "<rules>") -> np.ndarray:
    """Each independent frame's selected gesture (``none``, ``unknown`` included) under a raw
    gesture file: latches with no history are value against ``on``; the first gesture on wins."""
    return FastRules(raw, x).predict()


class FastRules:
    """The rules of one gesture file over fixed frames, with thresholds changed in place: each
    threshold of the file is traced once to the latches it sets, so a candidate costs a
    comparison of arrays, not a parse."""

    def __init__(self, raw: dict, x: np.ndarray):
        """``raw``: a gesture file as parsed YAML; ``x``: (N, F) processed-frame values."""
        gs = parse_gestures(raw, "<rules>")
        self.rules = rules = StaticRules(gs)
        self.min_confidence = gs.min_confidence
        self.u = rules.sign * x[:, rules.idx]
        self.conf = x[:, I_CONF]
        self.nt = rules.need_true.T.astype(np.float32)
        self.nf = rules.need_false.T.astype(np.float32)
        self.names = np.array(list(rules.names) + ["none", "unknown"])
        self._raw = raw
        self._latches: dict[tuple, np.ndarray] | None = None

    @property
    def latches(self) -> dict[tuple, np.ndarray]:
        """Threshold path -> the latches it sets (traced once, on first use)."""
        if self._latches is None:
            self._latches = {}
            for path in thresholds(self._raw):
                if path == ("min_confidence",):
                    continue
                probe = copy.deepcopy(self._raw)
                set_value(probe, path, float(get_value(self._raw, path)) + 0.0123)
                moved = StaticRules(parse_gestures(probe, "<rules>")).on != self.rules.on
                self._latches[path] = np.flatnonzero(moved)
        return self._latches

    def predict(
        self, on: np.ndarray | None = None, min_confidence: float | None = None, off: np.ndarray | None = None
    ) -> np.ndarray:
        """Each frame's gesture with the latches' ``on`` (default: the file's). With ``off``: what a
        stream of such frames is sure to show whatever each latch's history (a latch may still be
        on down to ``off``): needed-on latches at ``on``, needed-off ones at ``off``."""
        on = self.rules.on if on is None else on
        min_confidence = self.min_confidence if min_confidence is None else min_confidence
        state = (self.u >= on).astype(np.float32)
        sticky = state if off is None else (self.u >= off).astype(np.float32)
        violated = (1.0 - state) @ self.nt + sticky @ self.nf
        live = violated < 0.5
        n = len(self.rules.names)
        first = np.where(live.any(1), live.argmax(1), n)
        return self.names[np.where(self.conf >= min_confidence, first, n + 1)]


@dataclass
class Choice:
    """A threshold search's outcome: the chosen raw file, the objective before and after, and the
    thresholds it changed (``name: (before, after)``; ``moved``: threshold path -> new value)."""

    raw: dict
    before: float
    after: float
    changes: dict[str, tuple]
    moved: dict[tuple, float] = field(default_factory=dict)


def choose_thresholds(
    raw: dict,
    x: np.ndarray,
    truth: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None = None,
    objective: Objective = Objective(),
    passes: int = 2,
    reach: float | None = None,
    min_gain: float = 0.0,
) -> Choice:
    """Coordinate descent of every threshold of ``raw`` on frames ``x`` labelled ``truth``.

    ``guard``: (frames, their poses) no pose of which may be read worse than by ``raw``, as a
    stream. ``reach``: how far a threshold may move from ``raw``'s (None: its whole grid).
    ``min_gain``: how much a change must improve the objective to be taken."""
    start = raw
    raw = copy.deepcopy(raw)
    fast = FastRules(raw, x)
    syn = FastRules(raw, guard[0]) if guard is not None else None
    on, off = fast.rules.on.copy(), fast.rules.off.copy()
    conf = float(raw.get("min_confidence", fast.min_confidence))
    names = sorted(set(guard[1])) if guard is not None else []

    def guard_recall(c_on, c_off, c_conf):
        p = syn.predict(c_on, c_conf, c_off)
        return np.array([(p[guard[1] == n] == n).mean() for n in names])

    floor = guard_recall(on, off, conf) - 0.002 if syn is not None else None
    before = best = objective(scores(fast.predict(on, conf), truth))
    for _ in range(passes):
        improved = False
        for path in thresholds(raw):
            current = get_value(raw, path) if path[0] in raw else None
            origin = get_value(start, path) if path[0] in start else current
            for v in _grid(path, current if current is not None else 0.0):
                if v == current or (path == ("min_confidence",) and v < MIN_CONFIDENCE_FLOOR):
                    continue
                if reach is not None and origin is not None and abs(v - origin) > reach + 1e-9:
                    continue
                c_on, c_off, c_conf = on, off, conf
                if path == ("min_confidence",):
                    c_conf = float(v)
                else:
                    c_on, c_off = on.copy(), off.copy()
                    idx = fast.latches[path]
                    shift = fast.rules.sign[idx] * v - on[idx]  # the band keeps its width, as set_value
                    c_on[idx] += shift
                    c_off[idx] += shift
                sc = objective(scores(fast.predict(c_on, c_conf), truth))
                if sc > best + max(min_gain, 1e-9) and (
                    syn is None or (guard_recall(c_on, c_off, c_conf) >= floor).all()
                ):
                    best, on, off, conf, improved = sc, c_on, c_off, c_conf, True
                    set_value(raw, path, v)
                    current = v
        if not improved:
            break
    parse_gestures(raw, "<rules>")  # the chosen file is one the checker accepts
    moved = {
        p: get_value(raw, p)
        for p in thresholds(raw)
        if (get_value(start, p) if p[0] in start else None) != get_value(raw, p)
    }
    changes = {label(raw, p): (get_value(start, p) if p[0] in start else None, v) for p, v in moved.items()}
    return Choice(raw, before, best, changes, moved)


CALIBRATION_REACH = 0.16  # how far one person's frames may move a threshold from the shipped file's


def calibrate(
    raw: dict,
    x: np.ndarray,
    truth: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None = None,
    reach: float = CALIBRATION_REACH,
) -> Choice:
    """``raw``'s thresholds tuned to one person's labelled frames ``x`` / ``truth`` (a few of each
    pose): each may move at most ``reach`` from the file's, and only for a gain of more than one
    frame, so a handful of frames does not fit their noise."""
    if len(truth) == 0:
        raise ValueError("no labelled frames to calibrate on")
    return choose_thresholds(raw, x, truth, guard, reach=reach, min_gain=1.0 / len(truth))


def synthetic_guard(seeds: int = 10, every: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Frames (N, F) and poses of the synthetic hand's held textbook poses (every ``every``-th
    frame of ``seeds`` seeded people): what no threshold change may read worse."""
    from gesturefsm.hand.pipeline import HandPipeline
    from gesturefsm.hand.synthetic import SyntheticHand, Variability

    rows, labels = [], []
    for seed in range(seeds):
        for i, st in enumerate(HandPipeline().run(SyntheticHand(variability=Variability(seed=seed)))):
            pf = st.processed.get("right")
            if pf is not None and st.frame.label is not None and i % every == 0:
                rows.append(pf.values)
                labels.append(st.frame.label)
    return np.array(rows), np.array(labels)


def person_frames(files, gesture_names, label_map: dict | None = None, side: str = "right", where: str = ""):
    """(frames (N, F), labels) of ``side`` in one person's recordings ``files``, labels mapped by
    ``label_map`` onto ``gesture_names`` or ``none``: what :func:`calibrate` takes. No hand at all
    is a :class:`ConfigError` at ``where``."""
    from gesturefsm.errors import ConfigError
    from gesturefsm.recognize.evaluate import frames_of, prepare

    x, truth = frames_of(prepare(files, label_map or {}, set(gesture_names)), side)
    if len(truth) == 0:
        raise ConfigError(f"no {side} hand in any recording", where)
    return x, truth
