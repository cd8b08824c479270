"""A live Leap Motion / Ultraleap device through Ultraleap's Python bindings (``leap``).

The bindings are not on PyPI; without them this source says how to get them.
"""

from __future__ import annotations

import queue
from collections.abc import Iterator

import numpy as np

from gesturefsm.errors import DeviceError
from gesturefsm.hand.frame import Frame, Hand
from gesturefsm.hand.source import SourceBase, SourceSpec

INSTALL_HINT = (
    "the live Leap source needs Ultraleap's Python bindings (module 'leap'): install the "
    "Ultraleap Gemini tracking service, then `pip install` the leapc-python-bindings "
    "project from Ultraleap's GitHub; or use --source synthetic / a recording"
)


def _v(p) -> np.ndarray:
    return np.array((p.x, p.y, p.z), dtype=float) * 1e-3


def convert_hand(h) -> Hand:
    """A ``leap`` tracking-event hand -> :class:`Hand` (mm -> m)."""
    joints = np.full((5, 5, 3), np.nan)
    for f, digit in enumerate(h.digits):
        bones = digit.bones
        joints[f, 0] = _v(bones[0].prev_joint)
        for b in range(4):
            joints[f, b + 1] = _v(bones[b].next_joint)
    import leap  # noqa: F401  (only reached when the bindings imported)

    side = "left" if str(h.type).lower().endswith("left") else "right"
    return Hand(
        int(h.id),
        side,
        float(h.confidence),
        _v(h.palm.position),
        np.array((h.palm.normal.x, h.palm.normal.y, h.palm.normal.z)),
        np.array((h.palm.direction.x, h.palm.direction.y, h.palm.direction.z)),
        joints,
        _v(h.palm.velocity),
        _v(h.arm.next_joint),
        _v(h.arm.prev_joint),
    )


class LeapLiveSource(SourceBase):
    """Frames from the device as they arrive (~100 Hz)."""

    live = True

    def __init__(self, timeout_s: float = 2.0):
        try:
            import leap
        except ImportError:
            raise DeviceError(INSTALL_HINT) from None
        self._leap = leap
        self._queue: queue.Queue = queue.Queue(maxsize=256)
        self.timeout_s = timeout_s
        outer = self

        class _Listener(leap.Listener):
            def on_tracking_event(self, event):
                try:
                    outer._queue.put_nowait(event)
                except queue.Full:
                    pass  # the consumer is slow: drop rather than grow

        self._connection = leap.Connection()
        self._connection.add_listener(_Listener())
        self._ctx = self._connection.open()
        self._ctx.__enter__()

    def __iter__(self) -> Iterator[Frame]:
        while True:
            try:
                ev = self._queue.get(timeout=self.timeout_s)
            except queue.Empty:
                raise DeviceError(
                    f"no frame from the Leap device for {self.timeout_s} s "
                    "(is it plugged in and the tracking service running?)"
                ) from None
            hands = tuple(convert_hand(h) for h in ev.hands)
            yield Frame(ev.timestamp * 1e-6, hands, int(ev.tracking_frame_id))

    def close(self) -> None:
        """Close the connection to the device (again: nothing)."""
        ctx, self._ctx = getattr(self, "_ctx", None), None
        if ctx is not None:
            ctx.__exit__(None, None, None)


def open_leap(spec: SourceSpec) -> LeapLiveSource:
    """The Leap Motion device, live (the spec holds nothing it needs)."""
    return LeapLiveSource()
