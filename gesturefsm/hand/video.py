"""Camera hand sources: a video file (``video``) or a live camera (``webcam``), through MediaPipe.

Each image goes through a landmark detector (:mod:`gesturefsm.hand.mediapipe_hands`) and
the camera geometry (:mod:`gesturefsm.hand.camera`) into a :class:`Frame` like any other
source's, so every later stage works on camera hands unchanged. Camera landmarks jitter,
so these sources ask for One Euro filtering by default (``default_filter``; parameters
chosen on shared/data/video/hand.mp4 by ``bench/video.py``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from collections.abc import Callable, Iterator

import numpy as np

from gesturefsm.errors import DataError, DeviceError
from gesturefsm.hand.camera import CameraConfig, landmarks_to_hand, side_of
from gesturefsm.hand.filters import OneEuroConfig
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.mediapipe_hands import HandDetector, open_detector, quiet_stderr
from gesturefsm.hand.source import SOURCES, SourceBase

# FFmpeg's own log lines ("moov atom not found") would break the one-line error contract
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")

VIDEO_SUFFIXES = (".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm", ".mpg", ".mpeg")

# chosen on shared/data/video/hand.mp4 by bench/video.py: a still palm's jitter 5.0 -> 2.8 mm
# (most of it in depth, which comes from the hand's apparent size)
CAMERA_FILTER = OneEuroConfig(min_cutoff=2.0, beta=2.0)


_CV2 = None


def _cv2():
    """OpenCV, imported once (the webcam extra brings it along with MediaPipe)."""
    global _CV2
    if _CV2 is None:
        from gesturefsm.hand.mediapipe_hands import import_mediapipe

        import_mediapipe()
        import cv2

        _CV2 = cv2
    return _CV2


class _HandIds:
    """Stable ids per side while a hand stays in view; a new id after it was lost (so
    velocities restart instead of reading a jump as motion)."""

    def __init__(self) -> None:
        self._next = 1
        self._current: dict[str, int] = {}

    def assign(self, sides: list[str]) -> list[int]:
        """Ids for this frame's hands, given their sides in detection order."""
        ids, seen = [], set()
        for side in sides:
            if side in seen:  # a second hand of one side: its own id, never the first's
                ids.append(self._new())
                continue
            seen.add(side)
            if side not in self._current:
                self._current[side] = self._new()
            ids.append(self._current[side])
        for side in set(self._current) - seen:
            del self._current[side]
        return ids

    def _new(self) -> int:
        self._next += 1
        return self._next - 1


class CameraSource(SourceBase):
    """Images -> detector -> landmarks -> hands in sensor axes."""

    default_filter = CAMERA_FILTER

    def __init__(
        self,
        camera: CameraConfig | None = None,
        detector: HandDetector | None = None,
        model: str | None = None,
        complexity: int = 1,
    ):
        self.camera = camera or CameraConfig()
        self.detector = detector or open_detector(model, complexity=complexity)
        self._ids = _HandIds()
        self.stage_ms = {"decode": 0.0, "detect": 0.0, "map": 0.0}

    def frame_from_image(self, bgr: np.ndarray, t: float, index: int) -> Frame:
        """One BGR image (as OpenCV reads it) at ``t`` seconds -> a :class:`Frame`."""
        cv2 = _cv2()
        c0 = time.perf_counter()
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        dets = self.detector.detect(rgb, int(round(t * 1000)))
        c1 = time.perf_counter()
        h, w = bgr.shape[:2]
        sides = [side_of(d, self.camera.mirrored) for d in dets]
        ids = self._ids.assign(sides)
        hands = tuple(landmarks_to_hand(d, self.camera, w, h, i) for d, i in zip(dets, ids))
        pixels = {hd.side: np.asarray(d.image, float).reshape(21, 3)[:, :2] * (w, h) for d, hd in zip(dets, hands)}
        self.stage_ms["detect"] += (c1 - c0) * 1e3
        self.stage_ms["map"] += (time.perf_counter() - c1) * 1e3
        return Frame(t, hands, index, image=rgb, pixels=pixels)

    def close(self) -> None:
        """Release the detector (again: nothing)."""
        det, self.detector = getattr(self, "detector", None), None
        if det is not None:
            det.close()


def _resize(cv2, img: np.ndarray, width: int | None) -> np.ndarray:
    if width is None or img.shape[1] == width:
        return img
    height = int(round(img.shape[0] * width / img.shape[1]))
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)


@SOURCES.register("video")
class VideoSource(CameraSource):
    """The frames of a video file (anything OpenCV reads), timed by its frame rate; as fast
    as they decode, or at the video's own rate with ``realtime``. ``width`` rescales each
    image first (None: as recorded)."""

    def __init__(
        self,
        path: str | Path,
        camera: CameraConfig | None = None,
        model: str | None = None,
        width: int | None = 640,
        realtime: bool = False,
        complexity: int = 1,
        detector: HandDetector | None = None,
    ):
        self.path = Path(path)
        where = str(self.path)
        if not self.path.is_file():
            raise DataError("no such video file", where)
        cv2 = _cv2()
        with quiet_stderr():
            cap = cv2.VideoCapture(where)
        if not cap.isOpened():
            raise DataError("cannot read this as a video (truncated, corrupt, or not a video file)", where)
        self._cap = cap
        fps = cap.get(cv2.CAP_PROP_FPS)
        self.rate_hz = float(fps) if np.isfinite(fps) and 1.0 <= fps <= 1000.0 else 30.0
        self.declared_frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.width = width
        self.realtime = realtime
        super().__init__(camera, detector, model, complexity)

    def __iter__(self) -> Iterator[Frame]:
        cv2 = _cv2()
        n = 0
        wall0 = time.perf_counter()
        while True:
            c0 = time.perf_counter()
            with quiet_stderr():
                ok, img = self._cap.read()
            if not ok:
                break
            img = _resize(cv2, img, self.width)
            self.stage_ms["decode"] += (time.perf_counter() - c0) * 1e3
            t = n / self.rate_hz
            if self.realtime:
                wait = t - (time.perf_counter() - wall0)
                if wait > 0:
                    time.sleep(wait)
            yield self.frame_from_image(img, t, n)
            n += 1
        # a damaged file decodes up to the damage and then reads as ended
        if self.declared_frames and n < self.declared_frames - 1:
            raise DataError(
                f"the video ended after {n} of its {self.declared_frames} frames (truncated or corrupt)", str(self.path)
            )
        if n == 0:
            raise DataError("the video has no frames that decode", str(self.path))

    def close(self) -> None:
        """Release the video file and the detector."""
        cap, self._cap = getattr(self, "_cap", None), None
        if cap is not None:
            cap.release()
        super().close()


@SOURCES.register("webcam")
class WebcamSource(CameraSource):
    """A live camera (OpenCV index), timed by the clock at each grab.

    A camera that stops delivering frames: with ``reconnect`` (the dashboard) the source
    says so in ``problem``, yields nothing (so the engine sees the hand lost and holds the
    arm), and reopens the camera until it comes back; without, it raises
    :class:`DeviceError` after ``timeout_s``."""

    live = True  # frames keep coming until the consumer stops

    def __init__(
        self,
        index: int = 0,
        camera: CameraConfig | None = None,
        model: str | None = None,
        width: int = 640,
        height: int = 360,
        timeout_s: float = 2.0,
        reconnect: bool = False,
        complexity: int = 1,
        detector: HandDetector | None = None,
        capture_factory: Callable[[int], object] | None = None,
    ):
        cv2 = _cv2()
        self.index = index
        self.width, self.height = width or 640, height
        self.timeout_s = timeout_s
        self.reconnect = reconnect
        self.problem: str | None = None
        self._open = capture_factory or cv2.VideoCapture
        self._cap = self._connect()
        if self._cap is None:
            raise DeviceError(
                f"no camera at index {index} (OpenCV could not open it); "
                "try another --source webcam:INDEX, or --source video --file FILE"
            )
        self.rate_hz = 30.0
        super().__init__(camera, detector, model, complexity)

    def _connect(self):
        cv2 = _cv2()
        with quiet_stderr():
            cap = self._open(self.index)
            if not cap.isOpened():
                cap.release()
                return None
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        return cap

    def __iter__(self) -> Iterator[Frame]:
        cv2 = _cv2()
        t0 = time.monotonic()
        n = 0
        last_ok = time.monotonic()
        while True:
            ok, img = (False, None) if self._cap is None else self._cap.read()
            now = time.monotonic()
            if not ok:
                if now - last_ok >= self.timeout_s:
                    msg = f"camera {self.index} delivered no frame for {now - last_ok:.1f} s"
                    if not self.reconnect:
                        raise DeviceError(msg + " (unplugged, or in use by another program?)")
                    self.problem = msg + "; the arm holds; reconnecting"
                    if self._cap is not None:
                        self._cap.release()
                    self._cap = self._connect()
                time.sleep(0.05)
                continue
            if self.problem is not None:
                self.problem = None
            last_ok = now
            img = _resize(cv2, img, self.width if img.shape[1] > self.width else None)
            yield self.frame_from_image(img, now - t0, n)
            n += 1

    def close(self) -> None:
        """Release the camera and the detector."""
        cap, self._cap = getattr(self, "_cap", None), None
        if cap is not None:
            cap.release()
        super().close()
