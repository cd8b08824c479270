"""A learned static model naming the pose in the live loop, or saying ``unknown``: the
recognizer kind of a static model's card, which puts :class:`ModelPoses` in place of the
gesture file's latches.

Everything else is the frame recognizer's: the dynamic detectors and value gestures
of the gesture file, the events. The model's ``unknown`` (its abstention rule, or
tracking confidence under the file's ``min_confidence``) is a gesture of its own that
the machine's safety rules act on: it never fires an action.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gesturefsm.hand.features import I_CONF
from gesturefsm.recognize.events import NONE, UNKNOWN
from gesturefsm.recognize.kinds import Parts
from gesturefsm.recognize.recognizer import PoseReading
from gesturefsm.recognize.rules.gestureset import GestureSet
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.recognize.static.model import StaticModel


class ModelPoses:
    """One hand's pose named by a learned model: its top class (table 5.4: one probability per
    class), or ``unknown`` when it abstains or the tracking confidence is under the file's."""

    def __init__(self, model: StaticModel, gestures: GestureSet):
        self.model = model
        self.names = tuple(model.classes)
        self.min_confidence = gestures.min_confidence

    def name(self, x: np.ndarray, t: float) -> PoseReading:
        """The model's pose of frame ``x`` (it keeps no state between frames)."""
        if x[I_CONF] < self.min_confidence:
            return PoseReading(np.zeros(len(self.names), bool), UNKNOWN, np.zeros(len(self.names)), 0.0)
        p, _, _, labels = self.model.predict(x)
        probs = np.nan_to_num(p[0], nan=0.0, posinf=0.0, neginf=0.0)  # the model said unknown then
        top = str(labels[0])
        return PoseReading(
            probs >= 0.5, NONE if top == "none" else top, probs, float(probs.max()) if len(probs) else 0.0
        )

    def reset(self) -> None:
        """Nothing to forget: each frame is judged alone."""

    def set_gestures(self, gestures: GestureSet) -> None:
        """Only the gesture file's ``min_confidence`` reaches the model's namer."""
        self.min_confidence = gestures.min_confidence

    @property
    def abstain_below(self) -> float | None:
        """The model says ``unknown`` under this top probability (None: that test is off)."""
        return self.model.abstain.max_prob

    def set_abstain_below(self, max_prob: float) -> None:
        """Change the abstention threshold while the loop runs (the other tests stay)."""
        if not 0.0 <= max_prob <= 1.0:
            raise ValueError(f"an abstention threshold is a probability in [0, 1], got {max_prob}")
        self.model.abstain.max_prob = float(max_prob)


def static_model_parts(model_dir: Path | None) -> Parts:
    """The static model saved in ``model_dir`` naming each hand's pose (one model for both hands)."""
    model = staticmodel.load(model_dir)
    return Parts(poses=lambda gestures: ModelPoses(model, gestures))
