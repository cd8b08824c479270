"""The one threshold search: coordinate descent over a gesture file's thresholds.

Each threshold in turn (:meth:`Threshold.every`) is tried at every value of its grid
with the others fixed; the first value that beats the best score so far, by more than
``min_gain``, is taken; a pass that takes nothing ends the search. How a candidate is
scored is the caller's: a :class:`Scorer` judges the values of one threshold against
the file as it stands (replaying recordings as streams for ``gesturefsm tune``, or
comparing arrays of independent frames for ``gesturefsm calibrate``), and may refuse
a better value (a guard) before it is taken.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from gesturefsm.recognize.rules.gestureset import parse_gestures
from gesturefsm.recognize.rules.thresholds import Threshold


class Scorer(Protocol):
    """How a search judges candidates: scores, an optional veto, and what taking one changes."""

    def baseline(self, raw: dict) -> float:
        """The score of the starting file."""

    def scores(self, raw: dict, threshold: Threshold, values: Sequence[float]) -> list[float]:
        """The score of ``raw`` with ``threshold`` at each of ``values`` (``raw`` is not changed)."""

    def allowed(self, raw: dict, threshold: Threshold, value: float) -> bool:
        """Whether a better candidate may be taken (a guard's veto); asked only of improvements."""

    def take(self, threshold: Threshold, value: float) -> None:
        """``threshold`` is now ``value`` (after the search has set it in its file)."""


@dataclass
class SearchResult:
    """A search's outcome: the chosen raw file, the score before and after, and the thresholds
    it changed (``label: (before, after)``; ``moved``: threshold -> new value)."""

    raw: dict
    before: float
    after: float
    changes: dict[str, tuple]
    moved: dict[Threshold, float] = field(default_factory=dict)


def coordinate_descent(
    raw: dict,
    scorer: Scorer,
    passes: int = 2,
    reach: float | None = None,
    min_gain: float = 0.0,
    confidence_floor: float | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    score_name: str = "score",
) -> SearchResult:
    """The thresholds of ``raw`` chosen by coordinate descent under ``scorer``.

    ``reach``: how far a threshold may move from ``raw``'s (None: its whole grid);
    ``min_gain``: how much a value must beat the best score to be taken;
    ``confidence_floor``: the least ``min_confidence`` tried (a file must be able to say
    unknown); ``progress(done, total, note)`` after each threshold (total: every pass's), its
    note naming the best score so far as ``score_name``.
    The chosen file is one ``gesturefsm check`` accepts (it is parsed before it is returned).
    """
    start = raw
    raw = copy.deepcopy(raw)
    before = best = scorer.baseline(raw)
    steps = len(Threshold.every(raw))
    if progress is not None:
        progress(0, passes * steps, "")
    for n in range(passes):
        improved = False
        for i, th in enumerate(Threshold.every(raw)):
            current = th.get(raw)
            origin = th.get(start, current)
            values = [
                float(v)
                for v in th.grid(current if current is not None else 0.0)
                if v != current
                and not (th.is_confidence and confidence_floor is not None and v < confidence_floor)
                and not (reach is not None and origin is not None and abs(v - origin) > reach + 1e-9)
            ]
            for v, sc in zip(values, scorer.scores(raw, th, values)):  # the first best wins
                if sc > best + max(min_gain, 1e-9) and scorer.allowed(raw, th, v):
                    th.set(raw, v)
                    scorer.take(th, v)
                    best, improved = sc, True
            if progress is not None:
                progress(n * steps + i + 1, passes * steps, f"pass {n + 1}, {score_name} {best:.1%}")
        if not improved:
            if progress is not None:  # converged early: the passes left are not needed
                progress(passes * steps, passes * steps, f"converged, {score_name} {best:.1%}")
            break
    default_confidence = parse_gestures(start, "<rules>").min_confidence
    parse_gestures(raw, "<rules>")

    def value(r: dict, th: Threshold):
        return th.get(r, default_confidence if th.is_confidence else None)

    moved = {th: th.get(raw) for th in Threshold.every(raw) if value(start, th) != th.get(raw)}
    changes = {th.label(raw): (value(start, th), v) for th, v in moved.items()}
    return SearchResult(raw, before, best, changes, moved)
