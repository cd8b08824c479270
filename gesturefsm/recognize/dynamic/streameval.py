"""Scoring a spotter on a long labelled stream: detections vs the performed gestures.

A performed gesture is a run of frames labelled with its name (the synthetic hand
labels them). It is detected when a detection of the same name is emitted between
``early_s`` before its first frame and ``late_s`` after its last; each detection
counts once. Every other named detection is a false detection.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gesturefsm.hand.frame import Frame


@dataclass
class Span:
    """One performed gesture in a stream: its name, start and end (s)."""

    gesture: str
    start: float
    end: float


@dataclass
class StreamScore:
    """A spotter's score on a stream: gestures performed and detected, false detections, misses,
    latencies (s) of each detection from its gesture's start and end, and the stream's minutes."""

    performed: int
    detected: int
    false: list = field(default_factory=list)
    missed: list = field(default_factory=list)
    onset_latency_s: list = field(default_factory=list)  # emission - gesture start
    end_latency_s: list = field(default_factory=list)  # emission - gesture end
    minutes: float = 0.0

    @property
    def detection_rate(self) -> float:
        """Detected / performed (NaN when nothing was performed)."""
        return self.detected / self.performed if self.performed else float("nan")

    @property
    def false_per_min(self) -> float:
        """False detections a minute (NaN for an empty stream)."""
        return len(self.false) / self.minutes if self.minutes else float("nan")

    def as_dict(self) -> dict:
        """The score as JSON-ready figures, median latencies (s) included."""
        return {
            "performed": self.performed,
            "detected": self.detected,
            "detection_rate": round(self.detection_rate, 4),
            "false_detections": len(self.false),
            "false_per_min": round(self.false_per_min, 3),
            "minutes": round(self.minutes, 2),
            "onset_to_event_s_p50": round(float(np.median(self.onset_latency_s)), 3) if self.onset_latency_s else None,
            "end_to_event_s_p50": round(float(np.median(self.end_latency_s)), 3) if self.end_latency_s else None,
        }


def gesture_spans(frames: list[Frame], names) -> list[Span]:
    """Runs of consecutive frames labelled with one of ``names``."""
    out: list[Span] = []
    names = set(names)
    for f in frames:
        if f.label in names:
            if out and out[-1].gesture == f.label and f.timestamp - out[-1].end < 0.1:
                out[-1].end = f.timestamp
            else:
                out.append(Span(f.label, f.timestamp, f.timestamp))
    return out


def score_stream(
    spans: list[Span], detections, minutes: float, early_s: float = 0.3, late_s: float = 1.0
) -> StreamScore:
    """Match detections to performed spans: a detection of the same gesture from ``early_s`` before
    the start to ``late_s`` after the end (s) counts once; the rest are false."""
    sc = StreamScore(len(spans), 0, minutes=minutes)
    used: set[int] = set()
    for sp in spans:
        for j, d in enumerate(detections):
            if j not in used and d.gesture == sp.gesture and sp.start - early_s <= d.t <= sp.end + late_s:
                used.add(j)
                sc.detected += 1
                sc.onset_latency_s.append(d.t - sp.start)
                sc.end_latency_s.append(d.t - sp.end)
                break
        else:
            sc.missed.append(sp)
    sc.false = [d for j, d in enumerate(detections) if j not in used]
    return sc
