"""The landmark detector in its own thread: images in, detections out in capture order.

The detector (MediaPipe) is the slowest stage by far. Run in line, it waits for decoding,
the landmark mapping, the features, the recognizers and the engine, and they wait for it.
Here it runs on a thread of its own: while it works on one image the caller decodes the
next and maps and acts on the last, so a camera source runs at the detector's own rate
(MediaPipe's graph releases the GIL while it computes).

One worker, first in first out: a later image's hands can never arrive before an earlier
one's. For a video file every image is detected (the same detections, in the same order,
as run in line: MediaPipe tracks from frame to frame, so a skipped frame would change
them). A live camera wants the newest image instead: with ``newest_only`` an image still
waiting when a newer one comes is dropped, and counted.
"""

from __future__ import annotations

import atexit
import collections
import queue
import threading
import time
import weakref
from dataclasses import dataclass

import numpy as np

from gesturefsm.hand.camera import Landmarks
from gesturefsm.hand.mediapipe_hands import HandDetector


# what runs threads in native code (this worker, a camera's grab loop): closed before the
# interpreter ends, since a daemon thread killed inside MediaPipe or OpenCV aborts the
# whole process instead of exiting
_RUNNING: weakref.WeakSet = weakref.WeakSet()


def close_at_exit(obj) -> None:
    """Call ``obj.close()`` when the interpreter exits, unless ``obj`` is gone by then."""
    _RUNNING.add(obj)


@atexit.register
def _close_all() -> None:
    for obj in list(_RUNNING):
        obj.close()


@dataclass
class Shot:
    """One image on its way to the detector: its index and time in the stream, and when it
    was captured (``time.perf_counter()``, for the latency to the engine's tick)."""

    index: int
    t: float
    captured_s: float
    rgb: np.ndarray
    width: int
    height: int


@dataclass
class Detection:
    """What the detector found in one :class:`Shot`, how long it took, and the image itself (for
    the observers that show it: a Rerun recording draws the landmarks over it)."""

    index: int
    t: float
    captured_s: float
    width: int
    height: int
    landmarks: list[Landmarks]
    detect_ms: float
    rgb: np.ndarray | None = None


@dataclass
class ShotCounts:
    """Images captured, detected, and dropped as stale (a newer image came before the
    detector was free); nothing is dropped silently."""

    captured: int = 0
    detected: int = 0
    dropped: int = 0

    def as_dict(self) -> dict:
        """The counts as a dict."""
        return {"captured": self.captured, "detected": self.detected, "dropped": self.dropped}

    def text(self) -> str:
        """The counts in a sentence, the dropped ones with why."""
        out = f"{self.captured} images, {self.detected} detected"
        if self.dropped:
            out += f", {self.dropped} dropped as stale (the detector was slower than the camera)"
        return out


class DetectorThread:
    """``submit`` images, ``get`` their detections in the order submitted; one worker thread.

    An exception of the detector is raised again from the ``get`` that reaches it."""

    def __init__(self, detector: HandDetector, newest_only: bool = False):
        self.detector = detector
        self.newest_only = newest_only
        self.counts = ShotCounts()
        self._waiting: collections.deque[Shot | BaseException] = collections.deque()
        self._cond = threading.Condition()
        self._out: queue.Queue = queue.Queue()
        self._closed = False
        self._taken = 0
        self._thread = threading.Thread(target=self._work, daemon=True, name="hand-detector")
        self._thread.start()
        close_at_exit(self)

    @property
    def in_flight(self) -> int:
        """Images submitted whose detection has not been taken by ``get`` (dropped ones aside)."""
        c = self.counts
        return c.captured - c.dropped - self._taken

    def submit(self, shot: Shot) -> None:
        """Queue ``shot`` for the detector; with ``newest_only``, drop the one still waiting."""
        with self._cond:
            self.counts.captured += 1
            if self.newest_only and self._waiting and isinstance(self._waiting[-1], Shot):
                self._waiting.pop()
                self.counts.dropped += 1
            self._waiting.append(shot)
            self._cond.notify()

    def fail(self, error: BaseException) -> None:
        """Hand ``error`` (the source's, in its own thread) to the caller, after the images before it."""
        with self._cond:
            self._waiting.append(error)
            self._cond.notify()

    def get(self, timeout: float | None = None) -> Detection | None:
        """The next detection in capture order; None after ``timeout`` seconds without one."""
        try:
            item = self._out.get(timeout=timeout)
        except queue.Empty:
            return None
        if isinstance(item, BaseException):
            raise item
        self._taken += 1
        return item

    def _work(self) -> None:
        while True:
            with self._cond:
                while not self._waiting and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                shot = self._waiting.popleft()
            if isinstance(shot, BaseException):
                self._out.put(shot)
                return
            c0 = time.perf_counter()
            try:
                found = self.detector.detect(shot.rgb, int(round(shot.t * 1000)))
            except Exception as e:  # handed to the caller, which raises it in its own thread
                self._out.put(e)
                return
            ms = (time.perf_counter() - c0) * 1e3
            self.counts.detected += 1
            self._out.put(Detection(shot.index, shot.t, shot.captured_s, shot.width, shot.height, found, ms, shot.rgb))

    def close(self, timeout: float = 5.0) -> None:
        """Stop the worker after the image it is on (the detector itself stays open)."""
        with self._cond:
            self._closed = True
            self._waiting.clear()
            self._cond.notify()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)
        _RUNNING.discard(self)
