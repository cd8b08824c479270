"""A source's frames by time, pulled lazily: for loops that step on their own clock."""

from __future__ import annotations

from collections.abc import Iterable

from gesturefsm.hand.frame import Frame


class StreamClock:
    """``clock(t)`` returns the frames of ``frames`` stamped within ``t`` seconds of the first,
    each once, reading no further ahead than one frame (a video decodes as the loop advances).
    Exceptions of the source (a truncated video) surface from the call that reaches them."""

    def __init__(self, frames: Iterable[Frame]):
        self._it = iter(frames)
        self._next: Frame | None = None
        self._t0: float | None = None
        self.done = False

    def __call__(self, t: float) -> list[Frame]:
        out = []
        while not self.done:
            if self._next is None:
                try:
                    self._next = next(self._it)
                except StopIteration:
                    self.done = True
                    break
            f = self._next
            if self._t0 is None:
                self._t0 = f.timestamp
            if not f.independent and f.timestamp - self._t0 > t:
                break
            out.append(f)
            self._next = None
        return out
