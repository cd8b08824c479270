"""One interface for every hand source, and the guard that cleans what they yield.

A source iterates :class:`Frame` objects, knows its nominal rate and closes
cleanly (it is a context manager). Sources register under the names the CLI and
scenario YAML use: ``synthetic``, ``replay``, ``leapjs``, ``leap``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable
from collections.abc import Iterator

import numpy as np

from gesturefsm.hand.frame import Frame
from gesturefsm.registry import Registry


@runtime_checkable
class HandSource(Protocol):
    """What every source provides."""

    rate_hz: float

    def __iter__(self) -> Iterator[Frame]: ...

    def close(self) -> None:
        """Release the device, file or connection."""


class SourceBase:
    """Context-manager plumbing shared by the concrete sources."""

    rate_hz: float = 100.0

    def close(self) -> None:
        """Nothing to release (sources that hold something override this)."""
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


SOURCES: Registry = Registry("hand source")


@dataclass
class SkipCounts:
    """What the sanitizer dropped, by reason; nothing is dropped silently."""

    frames_in: int = 0
    frames_out: int = 0
    skipped: Counter = field(default_factory=Counter)
    first_reason: dict[str, str] = field(default_factory=dict)

    def skip(self, reason: str, detail: str) -> None:
        """Count one frame dropped for ``reason``, keeping the first ``detail`` of each reason."""
        self.skipped[reason] += 1
        self.first_reason.setdefault(reason, detail)

    def as_dict(self) -> dict:
        """Frames in and out and the skipped ones by reason, as a dict."""
        return {"frames_in": self.frames_in, "frames_out": self.frames_out, "skipped": dict(self.skipped)}


class FrameSanitizer:
    """Drop what later stages must never see, and count it.

    - a hand with NaN/inf or missing finger joints, or a bad side/confidence: the
      hand is dropped (``bad_hand``), the frame kept;
    - a hand of finite but impossible geometry (:meth:`Hand.geometry_problems`: a zero
      or degenerate palm normal or direction, the two not orthogonal, a bone longer
      than a hand's): the hand is dropped (``bad_geometry``), the frame kept;
    - a timestamp that is not finite, repeats, or goes backwards: the frame is
      dropped (``duplicate_timestamp`` / ``backwards_timestamp`` / ``bad_timestamp``);
    - a timestamp more than ``max_jump_s`` ahead of the last: that frame is dropped
      (``time_jump``) and the stream carries on from the last good time; if the next
      frame follows the jumped one, the stream really moved on and re-anchors there.
      (Before, one timestamp 1000 s ahead made every later frame "backwards".)
    Independent (static) frames carry no time order, so only hands are checked.
    """

    def __init__(self, max_jump_s: float = 10.0) -> None:
        self.counts = SkipCounts()
        self.max_jump_s = max_jump_s
        self._last_t = -np.inf
        self._jumped: float | None = None  # time of a frame dropped for jumping ahead

    def __call__(self, frame: Frame) -> Frame | None:
        c = self.counts
        c.frames_in += 1
        if not frame.independent:
            t = frame.timestamp
            if not np.isfinite(t):
                c.skip("bad_timestamp", f"frame {frame.id}: timestamp {t!r}")
                return None
            if t == self._last_t:
                c.skip("duplicate_timestamp", f"frame {frame.id}: t={t}")
                return None
            if t < self._last_t:
                c.skip("backwards_timestamp", f"frame {frame.id}: t={t} after {self._last_t}")
                return None
            if t - self._last_t > self.max_jump_s and self._last_t > -np.inf:
                if self._jumped is None or not 0 < t - self._jumped <= self.max_jump_s:
                    self._jumped = t
                    c.skip("time_jump", f"frame {frame.id}: t={t} is {t - self._last_t:.3g} s after {self._last_t}")
                    return None
                # the frame after a jump follows it: the clock really moved on, re-anchor here
            self._jumped = None
            self._last_t = t
        good = []
        for hand in frame.hands:
            problems = hand.problems()
            if problems:
                c.skip("bad_hand", f"frame {frame.id} hand {hand.id}: {'; '.join(problems)}")
                continue
            problems = hand.geometry_problems()
            if problems:
                c.skip("bad_geometry", f"frame {frame.id} hand {hand.id}: {'; '.join(problems)}")
            else:
                good.append(hand)
        if len(good) != len(frame.hands):
            frame = Frame(frame.timestamp, tuple(good), frame.id, frame.independent, frame.label)
        c.frames_out += 1
        return frame


def sanitized(frames, sanitizer: FrameSanitizer | None = None) -> Iterator[Frame]:
    """Yield the frames that pass ``sanitizer`` (a new one when not given)."""
    sanitizer = sanitizer or FrameSanitizer()
    for frame in frames:
        out = sanitizer(frame)
        if out is not None:
            yield out
