"""The ``idle`` hand source: an open hand held still over the sensor, for a run with nobody
driving (what the arm does when nothing is asked of it: it should stand still)."""

from __future__ import annotations

from gesturefsm.hand.source import SourceSpec
from gesturefsm.hand.synthetic import SyntheticHand, Variability

IDLE_S = 30.0  # how long the hand is held


def open_idle(spec: SourceSpec) -> SyntheticHand:
    """An open hand held still for ``IDLE_S`` seconds, with a person's tremor (seeded by ``spec.seed``)."""
    return SyntheticHand([{"pose": "open_hand", "hold": IDLE_S}], Variability(seed=spec.seed), "idle")
