"""Source -> sanitizer -> (filter) -> features -> memory: the hand stage as one object."""

from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Iterable, Iterator

from gesturefsm.hand.buffer import HandMemory
from gesturefsm.hand.features import FeatureExtractor, ProcessedFrame
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.source import FrameSanitizer


@dataclass
class HandStep:
    """What the hand stage produced for one frame."""

    frame: Frame
    processed: dict[str, ProcessedFrame] = field(default_factory=dict)


class HandPipeline:
    """Cleans frames, computes features and keeps them in per-hand ring buffers."""

    def __init__(self, capacity: int = 300, min_confidence: float = 0.0, filter_factory=None):
        self.sanitizer = FrameSanitizer()
        self.features = FeatureExtractor(min_confidence, filter_factory)
        self.memory = HandMemory(capacity)

    def step(self, frame: Frame) -> HandStep | None:
        """One frame in; ``None`` when the sanitizer dropped it."""
        frame = self.sanitizer(frame)
        if frame is None:
            return None
        processed = self.features.process(frame)
        self.memory.add(processed)
        return HandStep(frame, processed)

    def run(self, frames: Iterable[Frame]) -> Iterator[HandStep]:
        """The steps of ``frames``, leaving out frames the sanitizer dropped."""
        for frame in frames:
            out = self.step(frame)
            if out is not None:
                yield out

    def stats(self) -> dict:
        """What the sanitizer counted, plus hand changes and hands dropped for low confidence."""
        d = self.sanitizer.counts.as_dict()
        d["hand_changes"] = self.features.hand_changes
        d["low_confidence_hands"] = self.features.low_confidence
        return d
