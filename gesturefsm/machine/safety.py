"""The safety rules every behaviour gets (thesis guideline 6: no accidental or harmful motion).

- a hand lost or stale (no fresh frame for ``stale_s``) holds the arm; following
  resumes relative to where the arm is, never with a jump;
- an optional clutch gesture: the arm follows only while it is held;
- an e-stop (gesture or the ``estop`` event) stops every motion source from any state;
- ``unknown`` and low-confidence recognitions never fire actions, and static
  onsets count only once the gesture has lasted ``debounce_s``, and offsets once
  it has been gone ``release_s`` (the arm holds still meanwhile);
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
    - A static gesture's offset is held back until it has been gone ``release_s``
      (``releasing`` says so meanwhile): when the gesture is back sooner nothing
      happened, so a few frames read as ``none`` or as another gesture in the middle
      of a fist do not let go of a box. Another gesture's onset waits for that offset
      (the machine sees them in order), except an ``urgent`` one (the e-stop gesture):
      it ends the held gesture at once and is never delayed.
    - Losing the hand (or its tracking confidence) does not end a gesture: the
      machine gets ``no_hand`` / ``unknown`` but no offset, so a held box is not
      dropped because the sensor lost sight of the hand. When the hand is back with
      the same gesture nothing more happens; with another one the old gesture ends then.
    - Dynamic gestures (already whole when detected) and ``none`` pass at once
      (while an offset is held back, ``none`` / ``unknown`` / ``no_hand`` events of
      that hand wait with it, so the machine sees them in order, or not at all).
    """

    def __init__(
        self,
        debounce_s: float,
        release_s: float = 0.0,
        offsets: set[tuple[str, str]] | None = None,
        urgent: set[tuple[str | None, str]] = frozenset(),
    ):
        """``offsets``: the (side, gesture) pairs whose offsets are held back (those the behaviour
        has a trigger for; None: every static gesture's). ``urgent``: (side or None for either,
        gesture) pairs whose onsets never wait for a held-back offset."""
        self.debounce_s = debounce_s
        self.release_s = release_s
        self.offsets = offsets
        self.urgent = set(urgent)
        self.pending: dict[str, GestureEvent] = {}  # side -> onset not yet released
        self.live: dict[str, str] = {}  # side -> gesture whose onset was released
        self.suspended: dict[str, str] = {}  # side -> gesture live when the hand was lost
        self.ending: dict[str, GestureEvent] = {}  # side -> offset of the live gesture, held back
        self._after: dict[str, list[GestureEvent]] = {}  # side -> special events that came after it

    @property
    def releasing(self) -> bool:
        """True while a gesture's offset is held back (the machine still sees it held)."""
        return bool(self.ending)

    def _holds_back(self, side: str, gesture: str) -> bool:
        return self.release_s > 0 and (self.offsets is None or (side, gesture) in self.offsets)

    def _end(self, side: str, out: list[GestureEvent]) -> None:
        """Release a held-back offset and what came after it."""
        off = self.ending.pop(side)
        if self.live.get(side) == off.gesture:
            del self.live[side]
        out.append(off)
        after = self._after.pop(side, [])
        if after:
            out.append(after[-1])  # where the hand is now (none, no_hand), once

    def __call__(self, events: list[GestureEvent], tops: dict[str, str], t: float) -> list[GestureEvent]:
        out = []
        losing = {e.side for e in events if e.kind == "onset" and e.gesture in (NO_HAND, UNKNOWN)}
        for e in events:
            side = e.side
            if side in self.ending and e.source != "dynamic":
                if e.kind == "onset" and e.gesture in (NO_HAND, UNKNOWN):
                    # lost sight while letting go, or in a flicker: as if lost while held
                    self.suspended[side] = self.live.pop(side, self.ending[side].gesture)
                    del self.ending[side]
                    self._after.pop(side, None)
                elif e.gesture in (NONE, UNKNOWN, NO_HAND):
                    self._after.setdefault(side, []).append(e)
                    continue
                elif e.kind == "onset" and e.gesture == self.ending[side].gesture:
                    del self.ending[side]  # back before release_s: it never ended
                    self._after.pop(side, None)
                    continue
            if e.kind == "offset" and side in losing and self.live.get(side) == e.gesture:
                self.suspended[side] = self.live.pop(side)  # lost sight, not let go
                continue
            if e.kind == "onset" and side in self.suspended and e.gesture not in (NO_HAND, UNKNOWN):
                held = self.suspended.pop(side)
                if e.gesture == held:
                    self.live[side] = held  # back, still holding: carry on
                    continue
                off = GestureEvent("offset", held, e.t, side, source=e.source)
                if self._holds_back(side, held):  # back with another: it ends as any offset
                    self.live[side], self.ending[side] = held, off
                    if e.gesture == NONE:
                        self._after.setdefault(side, []).append(e)
                        continue
                else:
                    out.append(off)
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
                    del self.pending[e.side]  # too short: swallow the pair
                elif self.live.get(e.side) == e.gesture:
                    if self._holds_back(side, e.gesture):
                        self.ending[side] = e
                    else:
                        del self.live[e.side]
                        out.append(e)
            elif e.kind == "hold" and self.live.get(e.side) == e.gesture:
                out.append(e)
        for side, off in list(self.ending.items()):
            if t - off.t >= self.release_s:
                self._end(side, out)
        for side, e in list(self.pending.items()):
            if tops.get(side) == e.gesture and t - e.t >= self.debounce_s:
                if side in self.ending:
                    if (side, e.gesture) not in self.urgent and (None, e.gesture) not in self.urgent:
                        continue  # after the held gesture's offset, in order
                    self._end(side, out)
                del self.pending[side]
                self.live[side] = e.gesture
                out.append(e)
        return out


def speed_limited(current: np.ndarray, desired: np.ndarray, max_step: float) -> np.ndarray:
    """Move from ``current`` towards ``desired`` by at most ``max_step`` metres."""
    d = desired - current
    n = math.sqrt(float(d @ d))
    return desired.copy() if n <= max_step else current + d * (max_step / n)
