"""A learned static recognizer in the live loop: the model names the pose, or says ``unknown``.

Everything else is the deterministic recognizer's: the dynamic detectors and value
gestures of the gesture file, the events. The model's ``unknown`` (its abstention
rule, or tracking confidence under the file's ``min_confidence``) is a gesture of
its own that the machine's safety rules act on: it never fires an action.
"""

from __future__ import annotations

import numpy as np

from gesturefsm.hand.features import I_CONF
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer, Recognition
from gesturefsm.recognize.events import NONE, UNKNOWN
from gesturefsm.recognize.rules.gestureset import GestureSet
from gesturefsm.recognize.static.model import StaticModel


class LearnedRecognizer(DeterministicRecognizer):
    """The deterministic recognizer with a learned model naming the static pose (or ``unknown``)."""

    def __init__(self, model: StaticModel, gestures: GestureSet):
        super().__init__(gestures)
        self.model = model
        self.names = tuple(c for c in model.classes)  # table 5.4: one probability per class

    @property
    def abstain_below(self) -> float | None:
        """The model says ``unknown`` under this top probability (None: that test is off)."""
        return self.model.abstain.max_prob

    def set_abstain_below(self, max_prob: float) -> None:
        """Change the abstention threshold while the loop runs (the other tests stay)."""
        if not 0.0 <= max_prob <= 1.0:
            raise ValueError(f"an abstention threshold is a probability in [0, 1], got {max_prob}")
        self.model.abstain.max_prob = float(max_prob)

    def _one(self, st, pf, buf) -> Recognition:
        x, t = pf.values, pf.t
        if x[I_CONF] < self.min_confidence:
            probs = np.zeros(len(self.names))
            top = UNKNOWN
        else:
            p, _, _, labels = self.model.predict(x)
            probs = np.nan_to_num(p[0], nan=0.0, posinf=0.0, neginf=0.0)  # the model said unknown then
            top = str(labels[0])
            if top == "none":
                top = NONE
        active = probs >= 0.5
        events = st.tracker.update(top, t, float(probs.max()) if len(probs) else 0.0)
        fired, values = self._dynamic_and_values(st, x, t, top, buf, events)
        return Recognition(t, pf.side, self.names, active, top, fired, values, probabilities=probs, events=events)
