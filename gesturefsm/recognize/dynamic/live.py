"""A learned dynamic model spotting gestures in the live stream: the recognizer kind of every
dynamic model format (templates or ProMPs, the landmark network, their ensemble), which puts
:class:`ModelMotions` in place of the gesture file's detectors.

The static pose, the value gestures and the events stay the frame recognizer's; a
spotted gesture is an onset and an offset of ``source="dynamic"``, as a detector's.
"""

from __future__ import annotations

from pathlib import Path

from gesturefsm.hand.features import ProcessedFrame
from gesturefsm.recognize.dynamic import formats
from gesturefsm.recognize.dynamic.spotter import DynamicSpotter, SegmenterConfig
from gesturefsm.recognize.events import GestureEvent
from gesturefsm.recognize.kinds import Parts


class ModelMotions:
    """One hand's stream cut by the motion segmenter, each segment classified by the model."""

    def __init__(self, model, side: str, cfg: SegmenterConfig | None = None):
        self.spotter = DynamicSpotter(model, cfg or SegmenterConfig(), side)

    def update(self, pf: ProcessedFrame, top: str, buf) -> list[GestureEvent]:
        """The spotted gesture's onset and offset when a segment ends with a known gesture; the
        pose and the ring buffer are not read (the spotter keeps its own window of hands)."""
        det = self.spotter.update(pf.t, pf.hand)
        return [] if det is None else self.spotter.events(det)

    def reset(self) -> None:
        """The hand is lost: the open segment and the buffered hands are dropped."""
        self.spotter.reset()


def dynamic_model_parts(model_dir: Path | None) -> Parts:
    """The dynamic model saved in ``model_dir`` spotting gestures on each hand (one model for both)."""
    model = formats.load(model_dir)
    return Parts(motions=(lambda gestures, side: ModelMotions(model, side),))
