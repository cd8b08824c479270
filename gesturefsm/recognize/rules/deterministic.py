"""The gesture file's own rules as the parts of a frame recognizer.

:class:`RulePoses` names the static pose by the file's latches; :class:`RuleMotions`
runs the file's dynamic detectors. :class:`DeterministicRecognizer` is the frame
recognizer made of these two alone; a learned model replaces one of them (see
:mod:`gesturefsm.recognize.kinds`), so the rules recognizer is never subclassed or
wrapped to run one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX, I_CONF, ProcessedFrame
from gesturefsm.recognize.composed import FrameRecognizer
from gesturefsm.recognize.events import NONE, UNKNOWN, GestureEvent
from gesturefsm.recognize.kinds import Parts
from gesturefsm.recognize.recognizer import PoseReading
from gesturefsm.recognize.rules.detectors import DETECTORS
from gesturefsm.recognize.rules.gestureset import GestureSet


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

    @property
    def abstain_below(self) -> None:
        """The rules never abstain on a probability: they have none."""
        return None

    def set_abstain_below(self, max_prob: float) -> None:
        """Refused: the rules say ``unknown`` only under the file's ``min_confidence``."""
        raise ValueError("the rules have no abstention threshold (a learned static model has)")


class RuleMotions:
    """The gesture file's dynamic detectors on one hand; none runs while the pose is ``unknown``
    (tracking too poor to judge) or without the hand's recent frames."""

    def __init__(self, gestures: GestureSet, side: str):
        self.side = side
        self.detectors = [(d.name, DETECTORS.get(d.kind)(d.refractory_s, **d.params)) for d in gestures.dynamic]

    def update(self, pf: ProcessedFrame, top: str, buf) -> list[GestureEvent]:
        """An onset and an offset at ``pf.t`` for each detector that completes its gesture now."""
        if top == UNKNOWN or buf is None:
            return []
        events = []
        for name, det in self.detectors:
            if det.update(pf.t, pf.values, top, buf):
                events.append(GestureEvent("onset", name, pf.t, self.side, source="dynamic"))
                events.append(GestureEvent("offset", name, pf.t, self.side, source="dynamic"))
        return events

    def reset(self) -> None:
        """Every detector back to its start: a gesture under way is void."""
        for _, det in self.detectors:
            det.reset()


def rule_parts(model_dir: Path | None = None) -> Parts:
    """The gesture file's latches and detectors; the rules need no model (``model_dir`` unused)."""
    return Parts(poses=RulePoses, motions=(RuleMotions,))


class DeterministicRecognizer(FrameRecognizer):
    """The frame recognizer of the gesture file alone: its latches name the pose, its detectors
    spot its dynamic gestures. Only the parts are chosen here; nothing is overridden."""

    def __init__(self, gestures: GestureSet):
        parts = rule_parts()
        super().__init__(gestures, parts.poses, parts.motions)
