"""Gesture events, the one currency between recognizers and the state machine.

Kinds: ``onset`` (the selected gesture became ``gesture``), ``offset`` (it ended),
``hold`` (it has lasted ``held_s`` seconds, emitted once per configured mark).
Special gesture names: ``none`` (a hand, no gesture), ``unknown`` (a hand, but the
recognizer cannot tell: low tracking confidence or an abstaining model) and
``no_hand``. ``unknown`` is never ``none``: a behaviour must not act on it.
"""

from __future__ import annotations

from dataclasses import dataclass

NONE = "none"
UNKNOWN = "unknown"
NO_HAND = "no_hand"
SPECIAL = (NONE, UNKNOWN, NO_HAND)
KINDS = ("onset", "offset", "hold")


@dataclass(frozen=True, slots=True)
class GestureEvent:
    """One gesture event: onset, offset or hold of a gesture at ``t`` (s) on a side, how long it was
    held (s), its probability, and the kind of recognizer it came from."""

    kind: str
    gesture: str
    t: float
    side: str = "right"
    held_s: float = 0.0
    probability: float = 1.0
    source: str = "static"  # static | dynamic | value

    def __str__(self) -> str:
        extra = f" {self.held_s:.1f}s" if self.kind == "hold" else ""
        return f"{self.t:8.3f} {self.side:5s} {self.kind:6s} {self.gesture}{extra}"


class EventTracker:
    """Turns a per-frame selected gesture into onset / offset / hold events."""

    def __init__(self, side: str, hold_marks: tuple[float, ...] = (0.5, 1.0, 2.0), source: str = "static"):
        self.side = side
        self.hold_marks = tuple(sorted(hold_marks))
        self.source = source
        self.current = NO_HAND
        self.since = 0.0
        self._next_mark = 0

    def update(self, gesture: str, t: float, probability: float = 1.0) -> list[GestureEvent]:
        """The events of the gesture selected at ``t`` (s): offset and onset on a change, hold
        events as it passes the hold marks."""
        out: list[GestureEvent] = []
        if gesture != self.current:
            if self.current not in SPECIAL:
                out.append(GestureEvent("offset", self.current, t, self.side, t - self.since, probability, self.source))
            self.current, self.since, self._next_mark = gesture, t, 0
            out.append(GestureEvent("onset", gesture, t, self.side, 0.0, probability, self.source))
        elif gesture not in SPECIAL:
            held = t - self.since
            while self._next_mark < len(self.hold_marks) and held >= self.hold_marks[self._next_mark]:
                out.append(
                    GestureEvent(
                        "hold", gesture, t, self.side, self.hold_marks[self._next_mark], probability, self.source
                    )
                )
                self._next_mark += 1
        return out
