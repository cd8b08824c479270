"""What a live recognizer is, as its callers use it, and the two parts every one is made of.

The engine, the trace of ``gesturefsm recognize`` and the dashboard's live settings
need one thing of a recognizer (:class:`Recognizer`): frames in, one
:class:`Recognition` a hand out; forget everything; new thresholds of the same
gestures while running; an abstention threshold to read and change, where it has
one. Nothing else is asked of it, so anything with these members can drive a
machine.

Each recognizer that ships is one
:class:`~gesturefsm.recognize.composed.FrameRecognizer` with two kinds of part a hand:

- a :class:`PoseNamer` names the static pose: the gesture file's latches or a learned
  static model;
- :class:`MotionNamer` s say which dynamic gestures completed: the gesture file's
  detectors or a learned dynamic model spotting them in the stream.

A learned model is a part in place of the rules' part, never a subclass or a wrapper
of the rules recognizer: what is the same for every kind (value gestures, events,
lost hands, independent frames) is written once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from gesturefsm.recognize.events import GestureEvent

if TYPE_CHECKING:  # types only: the gesture file's parser and the hand stage are not needed to name them
    from gesturefsm.hand.buffer import HandMemory, RingBuffer
    from gesturefsm.hand.features import ProcessedFrame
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


@runtime_checkable
class Recognizer(Protocol):
    """Processed frames of both hands in, one :class:`Recognition` a hand out."""

    names: tuple[str, ...]  # the static gestures it names, in priority order

    def update(
        self,
        t: float,
        processed: dict[str, ProcessedFrame],
        memory: HandMemory | None = None,
        independent: bool = False,
    ) -> dict[str, Recognition]:
        """One frame at ``t`` (s): a recognition for each side with a hand, and for each side that
        lost its hand this frame (``no_hand``); ``independent`` frames carry nothing over from
        the frame before (a dataset's shuffled poses)."""
        ...

    def reset(self) -> None:
        """Forget both hands: the next frame is judged as the first."""
        ...

    def set_gestures(self, gestures: GestureSet) -> None:
        """New thresholds of the same gestures while running; a held gesture is not dropped by
        the change itself. Other gestures are a ``ValueError``: build a new recognizer."""
        ...

    @property
    def abstain_below(self) -> float | None:
        """The top probability under which it says ``unknown`` (None: it has no such threshold)."""
        ...

    def set_abstain_below(self, max_prob: float) -> None:
        """Change that threshold while running; a ``ValueError`` where there is none."""
        ...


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
        ...

    def reset(self) -> None:
        """Forget the hand: nothing carries over to its next frame."""
        ...

    def set_gestures(self, gestures: GestureSet) -> None:
        """New thresholds of the same gestures, while running."""
        ...

    @property
    def abstain_below(self) -> float | None:
        """Under this top probability the namer says ``unknown`` (None: no such threshold)."""
        ...

    def set_abstain_below(self, max_prob: float) -> None:
        """Change the abstention threshold; a ``ValueError`` for a namer without one."""
        ...


class MotionNamer(Protocol):
    """One hand's dynamic gestures, frame by frame: the gesture file's detectors or a learned
    model spotting them in the stream."""

    def update(self, pf: ProcessedFrame, top: str, buf: RingBuffer | None) -> list[GestureEvent]:
        """The onset and offset events of each dynamic gesture completed with frame ``pf``, whose
        selected pose is ``top``; ``buf`` is the hand's recent frames (None: not kept)."""
        ...

    def reset(self) -> None:
        """The hand is lost: a gesture under way is void."""
        ...
