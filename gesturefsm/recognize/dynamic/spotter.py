"""Spotting dynamic gestures in a continuous stream: a motion segmenter, then the dynamic model.

The hand's motion energy is its palm speed plus the speed of the fastest fingertip
relative to the palm (so a finger-only gesture such as ``pin`` counts), both taken
over ``lag_s`` (frame-to-frame differences of a Leap's millimetre jitter at 100 Hz
read as ~0.15 m/s of a still hand) and low-passed. A segment starts when the
energy rises over ``on_speed`` and ends when it has stayed under ``off_speed`` for
``quiet_s``; segments shorter than
``min_s`` are ignored and longer than ``max_s`` are cut off (a hand that keeps
moving is no gesture). The window, with ``pre_s`` before the onset, is classified by
the :class:`~gesturefsm.recognize.dynamic.model.DynamicModel`; a named gesture is
emitted as onset + offset events (``source="dynamic"``), ``unknown`` only logged.
After an emission the spotter is deaf for ``refractory_s``.

The training windows must be cut the same way: ``gesturefsm train dynamic --cut
motion`` runs this segmenter over each recording (:func:`motion_window`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.errors import DataError
from gesturefsm.hand.frame import Hand
from gesturefsm.recognize.events import UNKNOWN, GestureEvent
from gesturefsm.recognize.dynamic.trajectory import Track


@dataclass
class SegmenterConfig:
    """Motion segmenter settings: on and off speeds (m/s), durations (s), finger weight, and the
    span (s) and low-pass time constant (s) of the speeds."""

    on_speed: float = 0.25  # m/s
    off_speed: float = 0.15
    quiet_s: float = 0.08
    min_s: float = 0.15
    max_s: float = 2.0
    pre_s: float = 0.08
    finger_weight: float = 1.0
    lag_s: float = 0.05  # speeds over this span
    tau_s: float = 0.03  # low-pass of the speeds
    refractory_s: float = 0.3


class MotionSegmenter:
    """Feeds on (t, hand); returns the (start, end) times of each finished motion segment."""

    def __init__(self, cfg: SegmenterConfig | None = None):
        self.cfg = cfg or SegmenterConfig()
        self.reset()

    def reset(self) -> None:
        """Forget the history and any open segment; the motion energy back to 0."""
        self._hist: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._t = -np.inf
        self.energy = 0.0
        self._start: float | None = None
        self._quiet_since: float | None = None

    def update(self, t: float, hand: Hand | None) -> tuple[float, float] | None:
        """Feed one frame at ``t`` (s); returns a finished segment's (start, end) times (s), or None.
        A lost hand (None) voids the open segment."""
        c = self.cfg
        if hand is None:  # a lost hand ends nothing and starts nothing: the segment is void
            self.reset()
            return None
        if t <= self._t:
            return None
        step, self._t = t - self._t, t
        palm, rel = hand.palm_position, hand.joints[:, 4] - hand.palm_position
        h = self._hist
        h.append((t, palm, rel))
        while len(h) > 2 and t - h[1][0] >= c.lag_s:
            h.popleft()
        t0, palm0, rel0 = h[0]
        if t > t0:
            span = t - t0
            v = np.linalg.norm(palm - palm0) / span
            f = np.linalg.norm(rel - rel0, axis=1).max() / span
            a = step / (c.tau_s + step)
            self.energy += a * (v + c.finger_weight * f - self.energy)
        e = self.energy
        if self._start is None:
            if e > c.on_speed:
                self._start, self._quiet_since = t, None
            return None
        if t - self._start > c.max_s:  # moving on and on: not a gesture; wait for stillness
            if e < c.off_speed:
                self._start = None
            return None
        if e < c.off_speed:
            if self._quiet_since is None:
                self._quiet_since = t
            elif t - self._quiet_since >= c.quiet_s:
                start, end = self._start, self._quiet_since
                self._start = self._quiet_since = None
                if end - start >= c.min_s:
                    return start - c.pre_s, end
        else:
            self._quiet_since = None
        return None


def motion_window(
    t: np.ndarray, hands: list[Hand], cfg: SegmenterConfig | None = None, near: tuple[float, float] | None = None
) -> tuple[float, float]:
    """The segment the segmenter finds in a recording: the longest, or the one overlapping ``near`` most."""
    seg = MotionSegmenter(cfg)
    found = [w for ti, h in zip(t, hands) if (w := seg.update(float(ti), h)) is not None]
    if not found:
        raise DataError("the motion segmenter found no gesture in the recording")

    def score(w):
        if near is None:
            return w[1] - w[0]
        return min(w[1], near[1]) - max(w[0], near[0])

    return max(found, key=score)


@dataclass
class Detection:
    """One spotted gesture (a class, or unknown): its segment's start and end, when it was emitted
    (s), its probability and the hand's side."""

    gesture: str  # a class, or unknown
    start: float
    end: float
    t: float  # when it was emitted
    probability: float
    side: str = "right"


@dataclass
class DynamicSpotter:
    """One hand's stream -> detections of the model's gestures."""

    model: object  # DynamicModel
    cfg: SegmenterConfig = field(default_factory=SegmenterConfig)
    side: str = "right"

    def __post_init__(self) -> None:
        self.segmenter = MotionSegmenter(self.cfg)
        keep = int((self.cfg.max_s + self.cfg.pre_s + 1.0) * 200)
        self._buf: deque[tuple[float, Hand]] = deque(maxlen=keep)
        self._deaf_until = -np.inf
        self.log: list[Detection] = []

    def reset(self) -> None:
        """Forget the segmenter's state and the buffered frames."""
        self.segmenter.reset()
        self._buf.clear()

    def update(self, t: float, hand: Hand | None) -> Detection | None:
        """Feed one frame at ``t`` (s); returns a detection of a known gesture when a segment ends,
        else None (unknowns are logged only)."""
        if hand is None:
            self.reset()
            return None
        self._buf.append((t, hand))
        w = self.segmenter.update(t, hand)
        if w is None or t < self._deaf_until:
            return None
        part = [(ti, h) for ti, h in self._buf if w[0] <= ti <= w[1]]
        if len(part) < 4:
            return None
        track = Track.from_hands([p[0] for p in part], [p[1] for p in part])
        pred = self.model.predict([track])
        label = pred.labels[0]
        det = Detection(label, w[0], w[1], t, float(pred.probs[0].max()), self.side)
        self.log.append(det)
        if label == UNKNOWN:
            return None
        self._deaf_until = t + self.cfg.refractory_s
        return det

    def events(self, det: Detection) -> list[GestureEvent]:
        """A detection as gesture events: an onset and an offset at its emission time."""
        return [
            GestureEvent("onset", det.gesture, det.t, self.side, 0.0, det.probability, "dynamic"),
            GestureEvent("offset", det.gesture, det.t, self.side, det.t - det.start, det.probability, "dynamic"),
        ]
