"""A per-frame view of any source: what the recognizer selects, frame by frame.

``gesturefsm recognize`` writes one :class:`FrameTrace` per source frame as a JSON line; it
is what a person reads to see why a recording or a camera misbehaves (a hand lost, a
finger that never reads open, a gesture that flickers).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field
from collections.abc import Iterable, Iterator

from gesturefsm.hand.frame import Frame
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.recognize.events import NO_HAND


@dataclass
class FrameTrace:
    """One source frame as the recognizer saw it (for one side)."""

    frame: int
    t: float
    hand: bool
    selected: str
    on: list[str] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    dropped: bool = False  # the sanitizer dropped the frame (a bad timestamp or hand)

    def as_dict(self) -> dict:
        """The frame as a JSON-ready dict (``dropped`` only when the frame was)."""
        d = asdict(self)
        d["t"] = round(self.t, 4)
        if not self.dropped:
            del d["dropped"]
        return d


@dataclass
class TraceSummary:
    """Counts over a whole trace."""

    frames: int = 0
    hand_frames: int = 0
    selected: Counter = field(default_factory=Counter)
    onsets: Counter = field(default_factory=Counter)
    dropped: int = 0

    def add(self, tr: FrameTrace) -> None:
        """Count one frame: hand present, dropped, the gesture selected, the onsets."""
        self.frames += 1
        self.hand_frames += tr.hand
        self.dropped += tr.dropped
        self.selected[tr.selected] += 1
        for e in tr.events:
            if e["kind"] == "onset":
                self.onsets[e["gesture"]] += 1

    def as_dict(self) -> dict:
        """The counts as a JSON-ready dict, most common gestures first."""
        return {
            "frames": self.frames,
            "hand_frames": self.hand_frames,
            "dropped": self.dropped,
            "selected": dict(self.selected.most_common()),
            "onsets": dict(self.onsets.most_common()),
        }

    def text(self) -> str:
        """Human lines: how often each gesture was selected."""
        share = ", ".join(f"{g} {n} ({n / max(self.frames, 1):.0%})" for g, n in self.selected.most_common())
        onsets = ", ".join(f"{g} {n}" for g, n in self.onsets.most_common()) or "none"
        return (
            f"{self.frames} frames, a hand in {self.hand_frames}, {self.dropped} dropped by the sanitizer\n"
            f"  selected: {share}\n  onsets: {onsets}"
        )


def trace(
    frames: Iterable[Frame], recognizer, pipeline: HandPipeline | None = None, side: str = "right"
) -> Iterator[FrameTrace]:
    """Run ``frames`` through the hand stage and ``recognizer``; one trace per frame for ``side``.

    ``selected`` is what the recognizer selects now (thesis table 5.3), ``no_hand`` while
    that side has no hand; ``on`` the static gestures on plus the dynamic ones that fired;
    ``events`` every event of either side."""
    pipeline = pipeline or HandPipeline()
    selected = NO_HAND
    for i, frame in enumerate(frames):
        step = pipeline.step(frame)
        if step is None:
            yield FrameTrace(i, frame.timestamp, False, selected, dropped=True)
            continue
        recs = recognizer.update(frame.timestamp, step.processed, pipeline.memory, independent=frame.independent)
        events, on = [], []
        for s, r in recs.items():
            events += [{"kind": e.kind, "gesture": e.gesture, "side": e.side, "source": e.source} for e in r.events]
            if s == side:
                selected = r.top
                on = [n for n, a in zip(r.names, r.active.tolist()) if a] + list(r.fired)
        if side not in step.processed:
            selected = NO_HAND
        yield FrameTrace(i, frame.timestamp, side in step.processed, selected, on, events)
