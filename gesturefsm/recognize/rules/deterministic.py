"""The frame recognizer: a gesture file run frame by frame, as live.

Per frame and hand it gives thesis table 5.3 (an on/off per static gesture and
the index of the selected one), the dynamic gestures that completed, the value
gestures, and onset/offset/hold events of the selected gesture.

Which static pose a hand shows is one part of it, a *pose namer*: the gesture file's
latches (:class:`RulePoses`, the deterministic recognizer) or a learned model
(:class:`gesturefsm.recognize.static.live.ModelPoses`). The rest (the dynamic
detectors, the value gestures, the events) is the same for both, so a namer is
handed to the recognizer rather than the recognizer subclassed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from gesturefsm.hand.buffer import HandMemory
from gesturefsm.hand.features import FEATURE_INDEX, I_CONF, ProcessedFrame
from gesturefsm.hand.frame import SIDES
from gesturefsm.recognize.rules.detectors import DETECTORS
from gesturefsm.recognize.events import NO_HAND, NONE, UNKNOWN, EventTracker, GestureEvent
from gesturefsm.recognize.rules.gestureset import GestureSet


@dataclass
class Recognition:
    """What one recognizer says about one hand at one instant."""

    t: float
    side: str
    names: tuple[str, ...]  # static gesture names, priority order
    active: np.ndarray  # (G,) bool, several may be on
    top: str  # selected static gesture, or none / unknown / no_hand
    fired: list[str] = field(default_factory=list)  # dynamic gestures completed this frame
    values: dict[str, float] = field(default_factory=dict)
    probabilities: np.ndarray | None = None  # probabilistic recognizers only
    events: list[GestureEvent] = field(default_factory=list)

    @property
    def top_index(self) -> int:
        """The index of the selected gesture in ``names`` (-1 when it is none of them)."""
        return self.names.index(self.top) if self.top in self.names else -1


class StaticRules:
    """All latches of a gesture set updated at once; gestures are ANDs of latch literals."""

    def __init__(self, gs: GestureSet):
        lat = gs.latches
        self.idx = np.array([FEATURE_INDEX[l.feature] for l in lat], dtype=np.intp)
        sign = np.array([1.0 if l.above else -1.0 for l in lat])
        self.sign = sign
        self.on = sign * np.array([l.on for l in lat])
        self.off = sign * np.array([l.off for l in lat])
        g, c = len(gs.static), len(lat)
        self.need_true = np.zeros((g, c), bool)
        self.need_false = np.zeros((g, c), bool)
        for i, sg in enumerate(gs.static):
            for j, want in sg.literals:
                (self.need_true if want else self.need_false)[i, j] = True
        self.hold = np.array([sg.hold_s for sg in gs.static])
        self.names = tuple(sg.name for sg in gs.static)
        self.reset()

    def reset(self) -> None:
        """Every latch off and no gesture pending."""
        self.state = np.zeros(len(self.idx), bool)
        self.since = np.full(len(self.names), np.inf)

    def update(self, x: np.ndarray, t: float) -> np.ndarray:
        """Update the latches with frame ``x`` at ``t`` (s); returns which static gestures hold now
        (their literals true for their ``hold_s``)."""
        u = self.sign * x[self.idx]  # NaN compares False: a missing feature never turns a latch on
        self.state = (u >= self.on) | (self.state & (u >= self.off))
        raw = ~((self.need_true & ~self.state).any(1) | (self.need_false & self.state).any(1))
        self.since = np.where(raw, np.minimum(self.since, t), np.inf)
        return raw & (t - self.since >= self.hold)


@dataclass
class PoseReading:
    """A pose namer's answer for one frame: which static gestures hold, the selected one, and,
    for probabilistic namers, each class's probability and the top one's."""

    active: np.ndarray  # (G,) bool
    top: str
    probabilities: np.ndarray | None = None
    confidence: float | None = None


class PoseNamer(Protocol):
    """One hand's static pose, frame by frame: the gesture file's rules or a learned model."""

    names: tuple[str, ...]

    def name(self, x: np.ndarray, t: float) -> PoseReading:
        """The pose of frame ``x`` (feature vector) at ``t`` (s)."""

    def reset(self) -> None:
        """Forget the hand: nothing carries over to its next frame."""

    def set_gestures(self, gestures: GestureSet) -> None:
        """New thresholds of the same gestures, while running."""


class RulePoses:
    """The gesture file's latches name the pose: the first static gesture that holds, ``none``
    when none does, ``unknown`` under the file's ``min_confidence``."""

    def __init__(self, gestures: GestureSet):
        self.rules = StaticRules(gestures)
        self.names = self.rules.names
        self.min_confidence = gestures.min_confidence

    def name(self, x: np.ndarray, t: float) -> PoseReading:
        """The pose of frame ``x`` at ``t``: latches updated, priority order."""
        if x[I_CONF] < self.min_confidence:
            self.rules.reset()  # nothing carries over from a frame we could not judge
            return PoseReading(np.zeros(len(self.names), bool), UNKNOWN)
        active = self.rules.update(x, t)
        hits = np.flatnonzero(active)
        return PoseReading(active, self.names[hits[0]] if len(hits) else NONE)

    def reset(self) -> None:
        """Every latch off."""
        self.rules.reset()

    def set_gestures(self, gestures: GestureSet) -> None:
        """New thresholds; every latch keeps its state, so a held gesture is not dropped and
        re-detected by the change itself."""
        old, new = self.rules, StaticRules(gestures)
        new.state, new.since = old.state, old.since
        self.rules = new
        self.min_confidence = gestures.min_confidence


class ValueTracker:
    """Eq. 6.1: p* = (p - p_min) / (p_max - p_min), with a running min/max when ``adapt``."""

    def __init__(self, feature: str, lo: float, hi: float, adapt: bool):
        self.i = FEATURE_INDEX[feature]
        self.lo, self.hi, self.adapt = lo, hi, adapt

    def update(self, x: np.ndarray) -> float:
        """The normalised value in [0, 1] of frame ``x`` (NaN when its feature is missing)."""
        v = float(x[self.i])
        if v != v:
            return float("nan")
        if self.adapt:
            self.lo, self.hi = min(self.lo, v), max(self.hi, v)
        return min(1.0, max(0.0, (v - self.lo) / (self.hi - self.lo)))


def _detectors(gs: GestureSet) -> list:
    """Fresh (name, detector) pairs of the gesture file's dynamic gestures."""
    return [(d.name, DETECTORS.get(d.kind)(d.refractory_s, **d.params)) for d in gs.dynamic]


class _Side:
    def __init__(self, gs: GestureSet, side: str, poses: PoseNamer, detectors: bool = True):
        self.poses = poses
        self.detectors = _detectors(gs) if detectors else []
        self.values = [(v.name, ValueTracker(v.feature, v.lo, v.hi, v.adapt)) for v in gs.values]
        self.tracker = EventTracker(side, gs.hold_marks)
        self.visible = False


class DeterministicRecognizer:
    """Runs a :class:`GestureSet` over processed frames of both hands."""

    def __init__(
        self,
        gestures: GestureSet,
        detectors: bool = True,
        poses: Callable[[GestureSet], PoseNamer] = RulePoses,
    ):
        """``detectors=False``: the gesture file's dynamic detectors are off (a learned spotter
        takes their place); static and value gestures stay. ``poses`` makes each hand's pose
        namer from the gesture file (the file's rules by default)."""
        self.gestures = gestures
        self.make_poses = poses
        self.names = poses(gestures).names
        self.min_confidence = gestures.min_confidence
        self.detectors = detectors
        self.reset()

    def reset(self) -> None:
        """A fresh state for each side."""
        self._sides = {s: _Side(self.gestures, s, self.make_poses(self.gestures), self.detectors) for s in SIDES}

    def use_detectors(self, on: bool) -> None:
        """Turn the gesture set's dynamic detectors on or off."""
        self.detectors = on
        for st in self._sides.values():
            st.detectors = _detectors(self.gestures) if on else []

    def set_gestures(self, gestures: GestureSet) -> None:
        """New thresholds while running (the same gestures and latches): every latch keeps its
        state, so a held gesture is not dropped and re-detected by the change itself."""
        if [(l.feature, l.above) for l in gestures.latches] != [
            (l.feature, l.above) for l in self.gestures.latches
        ] or tuple(g.name for g in gestures.static) != tuple(g.name for g in self.gestures.static):
            raise ValueError("set_gestures changes thresholds only; rebuild the recognizer for new gestures")
        for st in self._sides.values():
            st.poses.set_gestures(gestures)
        self.gestures = gestures
        self.min_confidence = gestures.min_confidence

    def update(
        self,
        t: float,
        processed: dict[str, ProcessedFrame],
        memory: HandMemory | None = None,
        independent: bool = False,
    ) -> dict[str, Recognition]:
        """One frame at ``t`` (s): a :class:`Recognition` for each side with a hand, and for each side
        that lost its hand this frame; ``independent`` frames reset the rules' hold times first."""
        out = {}
        for side, st in self._sides.items():
            pf = processed.get(side)
            if pf is None:
                if st.visible:
                    st.visible = False
                    st.poses.reset()
                    for _, d in st.detectors:
                        d.reset()
                    out[side] = Recognition(
                        t,
                        side,
                        self.names,
                        np.zeros(len(self.names), bool),
                        NO_HAND,
                        events=st.tracker.update(NO_HAND, t),
                    )
                continue
            if independent:
                st.poses.reset()
            st.visible = True
            out[side] = self._one(st, pf, memory[side] if memory is not None else None)
        return out

    def _one(self, st: _Side, pf: ProcessedFrame, buf) -> Recognition:
        x, t = pf.values, pf.t
        pose = st.poses.name(x, t)
        top = pose.top
        events = st.tracker.update(top, t, 1.0 if pose.confidence is None else pose.confidence)
        fired, values = self._dynamic_and_values(st, x, t, top, buf, events)
        return Recognition(
            t, pf.side, self.names, pose.active, top, fired, values, probabilities=pose.probabilities, events=events
        )

    @property
    def abstain_below(self) -> float | None:
        """A learned namer says ``unknown`` under this top probability (None: rules, or that test off)."""
        return getattr(self._sides[SIDES[0]].poses, "abstain_below", None)

    def set_abstain_below(self, max_prob: float) -> None:
        """Change a learned namer's abstention threshold while the loop runs."""
        poses = self._sides[SIDES[0]].poses
        if not hasattr(poses, "set_abstain_below"):
            raise ValueError("the rules have no abstention threshold (a learned static model has)")
        poses.set_abstain_below(max_prob)  # the namers of both sides share one model

    @staticmethod
    def _dynamic_and_values(st, x, t, top, buf, events) -> tuple[list[str], dict[str, float]]:
        """Dynamic gestures (not while ``unknown``) and value gestures; appends their events."""
        fired = []
        if top != UNKNOWN and buf is not None:
            for name, det in st.detectors:
                if det.update(t, x, top, buf):
                    fired.append(name)
                    events.append(GestureEvent("onset", name, t, st.tracker.side, source="dynamic"))
                    events.append(GestureEvent("offset", name, t, st.tracker.side, source="dynamic"))
        return fired, {name: vt.update(x) for name, vt in st.values}
