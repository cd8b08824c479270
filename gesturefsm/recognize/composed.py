"""The frame recognizer: a gesture file run frame by frame, as live, by the parts it is given.

Per frame and hand it gives thesis table 5.3 (an on/off per static gesture and
the index of the selected one), the dynamic gestures that completed, the value
gestures, and onset/offset/hold events of the selected gesture. Which pose a hand
shows is its :class:`~gesturefsm.recognize.recognizer.PoseNamer`'s to say, which
dynamic gestures completed its :class:`~gesturefsm.recognize.recognizer.MotionNamer` s';
the rest (value gestures, events, a lost hand, independent frames) is the same for
every kind, so it is here once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from gesturefsm.hand.buffer import HandMemory
from gesturefsm.hand.features import FEATURE_INDEX, ProcessedFrame
from gesturefsm.hand.frame import SIDES
from gesturefsm.recognize.events import NO_HAND, EventTracker
from gesturefsm.recognize.recognizer import MotionNamer, PoseNamer, Recognition
from gesturefsm.recognize.rules.gestureset import GestureSet

# a part is made afresh for each hand (and again on reset) from the gesture file in use
PoseFactory = Callable[[GestureSet], PoseNamer]
MotionFactory = Callable[[GestureSet, str], MotionNamer]  # (gestures, side)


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


class _Hand:
    """One side's parts and what it remembers between frames."""

    def __init__(self, gs: GestureSet, side: str, poses: PoseFactory, motions: Sequence[MotionFactory]):
        self.poses = poses(gs)
        self.motions = [make(gs, side) for make in motions]
        self.values = [(v.name, ValueTracker(v.feature, v.lo, v.hi, v.adapt)) for v in gs.values]
        self.tracker = EventTracker(side, gs.hold_marks)
        self.visible = False


class FrameRecognizer:
    """Runs a :class:`GestureSet` over processed frames of both hands with the parts it is given:
    a pose namer and the motion namers of each hand (see :mod:`gesturefsm.recognize.recognizer`)."""

    def __init__(self, gestures: GestureSet, poses: PoseFactory, motions: Sequence[MotionFactory] = ()):
        """``poses`` and each of ``motions`` make one hand's part from the gesture file (and, for a
        motion namer, the side); no ``motions``: no dynamic gestures."""
        self.gestures = gestures
        self.make_poses = poses
        self.make_motions = tuple(motions)
        self.names = poses(gestures).names
        self.min_confidence = gestures.min_confidence
        self.reset()

    def reset(self) -> None:
        """A fresh state for each side."""
        self._hands = {s: _Hand(self.gestures, s, self.make_poses, self.make_motions) for s in SIDES}

    def set_gestures(self, gestures: GestureSet) -> None:
        """New thresholds while running (the same gestures and latches): every latch keeps its
        state, so a held gesture is not dropped and re-detected by the change itself."""
        if [(l.feature, l.above) for l in gestures.latches] != [
            (l.feature, l.above) for l in self.gestures.latches
        ] or tuple(g.name for g in gestures.static) != tuple(g.name for g in self.gestures.static):
            raise ValueError("set_gestures changes thresholds only; rebuild the recognizer for new gestures")
        for hand in self._hands.values():
            hand.poses.set_gestures(gestures)
        self.gestures = gestures
        self.min_confidence = gestures.min_confidence

    @property
    def abstain_below(self) -> float | None:
        """The pose namer's abstention threshold (None: the rules, or a model with that test off)."""
        return self._hands[SIDES[0]].poses.abstain_below

    def set_abstain_below(self, max_prob: float) -> None:
        """Change the pose namers' abstention threshold while the loop runs."""
        for hand in self._hands.values():
            hand.poses.set_abstain_below(max_prob)

    def update(
        self,
        t: float,
        processed: dict[str, ProcessedFrame],
        memory: HandMemory | None = None,
        independent: bool = False,
    ) -> dict[str, Recognition]:
        """One frame at ``t`` (s): a :class:`Recognition` for each side with a hand, and for each side
        that lost its hand this frame; ``independent`` frames reset the pose namers first."""
        out = {}
        for side, hand in self._hands.items():
            pf = processed.get(side)
            if pf is None:
                if hand.visible:
                    out[side] = self._lost(hand, side, t)
                continue
            if independent:
                hand.poses.reset()
            hand.visible = True
            out[side] = self._one(hand, pf, memory[side] if memory is not None else None)
        return out

    def _lost(self, hand: _Hand, side: str, t: float) -> Recognition:
        hand.visible = False
        hand.poses.reset()
        for m in hand.motions:
            m.reset()
        off = np.zeros(len(self.names), bool)
        return Recognition(t, side, self.names, off, NO_HAND, events=hand.tracker.update(NO_HAND, t))

    def _one(self, hand: _Hand, pf: ProcessedFrame, buf) -> Recognition:
        x, t = pf.values, pf.t
        pose = hand.poses.name(x, t)
        events = hand.tracker.update(pose.top, t, 1.0 if pose.confidence is None else pose.confidence)
        fired = []
        for m in hand.motions:
            done = m.update(pf, pose.top, buf)
            fired += [e.gesture for e in done if e.kind == "onset"]
            events += done
        values = {name: vt.update(x) for name, vt in hand.values}
        return Recognition(t, pf.side, self.names, pose.active, pose.top, fired, values, pose.probabilities, events)
