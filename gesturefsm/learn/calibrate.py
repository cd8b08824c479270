"""Thresholds chosen on labelled frames: for a dataset of people, or one person's calibration.

A gesture file's thresholds (``min_confidence``, the open / touch latches, every ``when``)
are chosen by the one coordinate descent (:mod:`gesturefsm.learn.search`) on independent
frames, each frame judged on its own:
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
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.hand.features import I_CONF
from gesturefsm.learn.search import SearchResult, coordinate_descent
from gesturefsm.recognize.rules.deterministic import StaticRules
from gesturefsm.recognize.rules.gestureset import parse_gestures
from gesturefsm.recognize.rules.thresholds import Threshold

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
        self._latches: dict[Threshold, np.ndarray] | None = None

    @property
    def latches(self) -> dict[Threshold, np.ndarray]:
        """Threshold -> the latches it sets (traced once, on first use)."""
        if self._latches is None:
            self._latches = {}
            for th in Threshold.every(self._raw):
                if th.is_confidence:
                    continue
                probe = copy.deepcopy(self._raw)
                th.set(probe, float(th.get(self._raw)) + 0.0123)
                moved = StaticRules(parse_gestures(probe, "<rules>")).on != self.rules.on
                self._latches[th] = np.flatnonzero(moved)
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


class FrameScorer:
    """Scores candidates on independent frames as arrays: a threshold's values shift the latches it
    sets (the band keeps its width, as :meth:`Threshold.set`), no file is parsed. A guard's poses,
    judged as a stream, may read no worse than under the starting file."""

    def __init__(self, raw: dict, x: np.ndarray, truth: np.ndarray, guard, objective: Objective):
        self.fast, self.truth, self.objective = FastRules(raw, x), truth, objective
        self.on, self.off = self.fast.rules.on.copy(), self.fast.rules.off.copy()
        self.conf = float(raw.get("min_confidence", self.fast.min_confidence))
        self.guard = guard
        self.syn = FastRules(raw, guard[0]) if guard is not None else None
        self.names = sorted(set(guard[1])) if guard is not None else []
        self.floor = self._guard_recall(self.on, self.off, self.conf) - 0.002 if self.syn is not None else None

    def _guard_recall(self, on, off, conf) -> np.ndarray:
        p = self.syn.predict(on, conf, off)
        return np.array([(p[self.guard[1] == n] == n).mean() for n in self.names])

    def _candidate(self, th: Threshold, v: float):
        if th.is_confidence:
            return self.on, self.off, float(v)
        on, off = self.on.copy(), self.off.copy()
        idx = self.fast.latches[th]
        shift = self.fast.rules.sign[idx] * v - on[idx]
        on[idx] += shift
        off[idx] += shift
        return on, off, self.conf

    def baseline(self, raw: dict) -> float:
        """The starting file's objective."""
        return self.objective(scores(self.fast.predict(self.on, self.conf), self.truth))

    def scores(self, raw: dict, threshold: Threshold, values: Sequence[float]) -> list[float]:
        """The objective with ``threshold`` at each value."""
        out = []
        for v in values:
            on, _, conf = self._candidate(threshold, v)
            out.append(self.objective(scores(self.fast.predict(on, conf), self.truth)))
        return out

    def allowed(self, raw: dict, threshold: Threshold, value: float) -> bool:
        """No guard pose read worse than under the starting file."""
        return self.syn is None or bool((self._guard_recall(*self._candidate(threshold, value)) >= self.floor).all())

    def take(self, threshold: Threshold, value: float) -> None:
        """The latches (or the confidence) now stand at ``value``."""
        self.on, self.off, self.conf = self._candidate(threshold, value)


def choose_thresholds(
    raw: dict,
    x: np.ndarray,
    truth: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None = None,
    objective: Objective = Objective(),
    passes: int = 2,
    reach: float | None = None,
    min_gain: float = 0.0,
) -> SearchResult:
    """Coordinate descent of every threshold of ``raw`` on frames ``x`` labelled ``truth``.

    ``guard``: (frames, their poses) no pose of which may be read worse than by ``raw``, as a
    stream. ``reach``: how far a threshold may move from ``raw``'s (None: its whole grid).
    ``min_gain``: how much a change must improve the objective to be taken."""
    scorer = FrameScorer(raw, x, truth, guard, objective)
    return coordinate_descent(
        raw, scorer, passes, reach=reach, min_gain=min_gain, confidence_floor=MIN_CONFIDENCE_FLOOR
    )


CALIBRATION_REACH = 0.16  # how far one person's frames may move a threshold from the shipped file's


def calibrate(
    raw: dict,
    x: np.ndarray,
    truth: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None = None,
    reach: float = CALIBRATION_REACH,
) -> SearchResult:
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
    from gesturefsm.learn.evaluate import frames_of, prepare

    x, truth = frames_of(prepare(files, label_map or {}, set(gesture_names)), side)
    if len(truth) == 0:
        raise ConfigError(f"no {side} hand in any recording", where)
    return x, truth
