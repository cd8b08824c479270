"""The safety rules every behaviour gets (thesis guideline 6: no accidental or harmful motion).

- a hand lost or stale (no fresh frame for ``stale_s``) holds the arm; following
  resumes relative to where the arm is, never with a jump;
- an optional clutch gesture: the arm follows only while it is held;
- an e-stop (gesture or the ``estop`` event) stops every motion source from any state;
- ``unknown`` and low-confidence recognitions never fire actions, and static
  onsets count only once the gesture has lasted ``debounce_s``;
- every commanded position is clamped to the workspace and moves no faster than
  ``max_speed``.
"""

from __future__ import annotations

import math

import numpy as np

from gesturefsm.recognize.events import NO_HAND, NONE, UNKNOWN, GestureEvent


class Debouncer:
    """Conditions gesture events for the machine.

    - A static gesture's onset is held back until the gesture has lasted
      ``debounce_s``; one that ends sooner produces neither onset nor offset, so the
      machine never sees a flicker.
    - Losing the hand (or its tracking confidence) does not end a gesture: the
      machine gets ``no_hand`` / ``unknown`` but no offset, so a held box is not
      dropped because the sensor lost sight of the hand. When the hand is back with
      the same gesture nothing more happens; with another one the old gesture ends then.
    - Dynamic gestures (already whole when detected) and ``none`` pass at once.
    """

    def __init__(self, debounce_s: float):
        self.debounce_s = debounce_s
        self.pending: dict[str, GestureEvent] = {}   # side -> onset not yet released
        self.live: dict[str, str] = {}               # side -> gesture whose onset was released
        self.suspended: dict[str, str] = {}          # side -> gesture live when the hand was lost

    def __call__(self, events: list[GestureEvent], tops: dict[str, str], t: float) -> list[GestureEvent]:
        out = []
        losing = {e.side for e in events if e.kind == "onset" and e.gesture in (NO_HAND, UNKNOWN)}
        for e in events:
            side = e.side
            if e.kind == "offset" and side in losing and self.live.get(side) == e.gesture:
                self.suspended[side] = self.live.pop(side)   # lost sight, not let go
                continue
            if e.kind == "onset" and side in self.suspended and e.gesture not in (NO_HAND, UNKNOWN):
                held = self.suspended.pop(side)
                if e.gesture == held:
                    self.live[side] = held                   # back, still holding: carry on
                    continue
                out.append(GestureEvent("offset", held, e.t, side, source=e.source))
            if e.kind == "hold" and side in self.suspended:
                continue
            if e.source == "dynamic" or e.gesture in (NONE, UNKNOWN, NO_HAND):
                if e.kind == "onset" and e.gesture in (NONE, UNKNOWN, NO_HAND):
                    self.pending.pop(e.side, None)
                out.append(e)
            elif e.kind == "onset":
                self.pending[e.side] = e
            elif e.kind == "offset":
                if self.pending.get(e.side) is not None and self.pending[e.side].gesture == e.gesture:
                    del self.pending[e.side]          # too short: swallow the pair
                elif self.live.get(e.side) == e.gesture:
                    del self.live[e.side]
                    out.append(e)
            elif e.kind == "hold" and self.live.get(e.side) == e.gesture:
                out.append(e)
        for side, e in list(self.pending.items()):
            if tops.get(side) == e.gesture and t - e.t >= self.debounce_s:
                del self.pending[side]
                self.live[side] = e.gesture
                out.append(e)
        return out


def speed_limited(current: np.ndarray, desired: np.ndarray, max_step: float) -> np.ndarray:
    """Move from ``current`` towards ``desired`` by at most ``max_step`` metres."""
    d = desired - current
    n = math.sqrt(float(d @ d))
    return desired.copy() if n <= max_step else current + d * (max_step / n)
