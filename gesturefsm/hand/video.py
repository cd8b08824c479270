"""Camera hand sources: a video file (``video``) or a live camera (``webcam``), through MediaPipe.

Each image goes through a landmark detector (:mod:`gesturefsm.hand.mediapipe_hands`) and
the camera geometry (:mod:`gesturefsm.hand.camera`) into a :class:`Frame` like any other
source's, so every later stage works on camera hands unchanged. The detector runs in a
thread of its own (:mod:`gesturefsm.hand.detector_thread`) beside the decoding, the mapping
and whatever consumes the frames, so a source runs at the detector's own rate.

Camera landmarks jitter, so these sources ask for One Euro filtering by default
(``default_filter``; parameters chosen on shared/data/video/hand.mp4 by ``bench/video.py``).
"""

from __future__ import annotations

import os
import threading
import time
from collections import OrderedDict
from pathlib import Path
from collections.abc import Callable, Iterator

import numpy as np

from gesturefsm.errors import ConfigError, DataError, DeviceError
from gesturefsm.hand.camera import CameraConfig, landmarks_to_hand, side_of
from gesturefsm.hand.detector_thread import Detection, DetectorThread, Shot, ShotCounts, close_at_exit
from gesturefsm.hand.filters import OneEuroConfig
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.mediapipe_hands import HandDetector, open_detector, quiet_stderr
from gesturefsm.hand.source import SourceBase, SourceKind, SourceSpec

# FFmpeg's own log lines ("moov atom not found") would break the one-line error contract
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")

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


LOOKAHEAD = 2  # images a video keeps at the detector: one it works on, one waiting
CAPTURE_TIMES_KEPT = 256  # frames whose capture time stays known (for the latency to the tick)


class CameraSource(SourceBase):
    """Images -> detector (its own thread) -> landmarks -> hands in sensor axes.

    The caller's thread decodes and maps; the detector runs beside it
    (:mod:`gesturefsm.hand.detector_thread`). ``counts`` says how many images were
    captured, detected and dropped as stale; :meth:`capture_time` when a frame's image was
    read, so a consumer can measure the latency from capture to its own tick."""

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
        self.counts = ShotCounts()
        self._captured: OrderedDict[int, float] = OrderedDict()
        self._worker: DetectorThread | None = None

    def shot(self, bgr: np.ndarray, t: float, index: int, captured_s: float) -> Shot:
        """One BGR image (as OpenCV reads it) at ``t`` seconds, ready for the detector."""
        cv2 = _cv2()
        h, w = bgr.shape[:2]
        return Shot(index, t, captured_s, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), w, h)

    def frame_from_detection(self, det: Detection) -> Frame:
        """The detector's landmarks of one image -> a :class:`Frame` of hands in sensor axes."""
        c0 = time.perf_counter()
        sides = [side_of(d, self.camera.mirrored) for d in det.landmarks]
        ids = self._ids.assign(sides)
        hands = tuple(landmarks_to_hand(d, self.camera, det.width, det.height, i) for d, i in zip(det.landmarks, ids))
        wh = (det.width, det.height)
        pixels = {hd.side: np.asarray(d.image, float).reshape(21, 3)[:, :2] * wh for d, hd in zip(det.landmarks, hands)}
        self.stage_ms["detect"] += det.detect_ms
        self.stage_ms["map"] += (time.perf_counter() - c0) * 1e3
        self._captured[det.index] = det.captured_s
        if len(self._captured) > CAPTURE_TIMES_KEPT:
            self._captured.popitem(last=False)
        return Frame(det.t, hands, det.index, image=det.rgb, pixels=pixels)

    def frame_from_image(self, bgr: np.ndarray, t: float, index: int) -> Frame:
        """One BGR image at ``t`` seconds -> a :class:`Frame`, detected in the caller's thread."""
        s = self.shot(bgr, t, index, time.perf_counter())
        c0 = time.perf_counter()
        found = self.detector.detect(s.rgb, int(round(t * 1000)))
        ms = (time.perf_counter() - c0) * 1e3
        return self.frame_from_detection(Detection(index, t, s.captured_s, s.width, s.height, found, ms, s.rgb))

    def capture_time(self, frame_id: int) -> float | None:
        """When the image of frame ``frame_id`` was read (``time.perf_counter()``), for one of
        the last frames yielded; else None."""
        return self._captured.get(frame_id)

    def _start_worker(self, newest_only: bool) -> DetectorThread:
        self._stop_worker()
        self._worker = DetectorThread(self.detector, newest_only)
        self.counts = self._worker.counts
        return self._worker

    def _stop_worker(self) -> None:
        worker, self._worker = self._worker, None
        if worker is not None:
            worker.close()

    def close(self) -> None:
        """Stop the detector's thread, then release the detector (again: nothing)."""
        self._stop_worker()
        det, self.detector = getattr(self, "detector", None), None
        if det is not None:
            det.close()


def _resize(cv2, img: np.ndarray, width: int | None) -> np.ndarray:
    if width is None or img.shape[1] == width:
        return img
    height = int(round(img.shape[0] * width / img.shape[1]))
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)


class VideoSource(CameraSource):
    """The frames of a video file (anything OpenCV reads), timed by its frame rate: every
    frame, in order, as fast as the detector allows, or at the video's own rate with
    ``realtime`` (no image is read before its time). ``width`` rescales each image first
    (None: as recorded)."""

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

    def _read(self, n: int) -> Shot | None:
        """Frame ``n`` decoded and scaled, or None where the file ends (or stops decoding)."""
        c0 = time.perf_counter()
        with quiet_stderr():
            ok, img = self._cap.read()
        if not ok:
            return None
        captured = time.perf_counter()
        shot = self.shot(_resize(_cv2(), img, self.width), n / self.rate_hz, n, captured)
        self.stage_ms["decode"] += (time.perf_counter() - c0) * 1e3
        return shot

    def __iter__(self) -> Iterator[Frame]:
        # every frame, in order: LOOKAHEAD images at the detector, so it never waits for us
        worker = self._start_worker(newest_only=False)
        n, ended = 0, False
        wall0 = 0.0  # when the first image was read: the file's time 0 on the wall clock
        try:
            while True:
                timeout = None
                while not ended and worker.in_flight < LOOKAHEAD:
                    if self.realtime and n:  # an image is not read before its time in the file
                        wait = n / self.rate_hz - (time.perf_counter() - wall0)
                        if wait > 0:
                            if worker.in_flight:
                                timeout = wait
                                break
                            time.sleep(wait)
                    shot = self._read(n)
                    if shot is None:
                        ended = True
                        break
                    if n == 0:
                        wall0 = shot.captured_s
                    worker.submit(shot)
                    n += 1
                if worker.in_flight == 0:
                    break
                det = worker.get(timeout)
                if det is not None:
                    yield self.frame_from_detection(det)
        finally:
            if self._worker is worker:
                self._stop_worker()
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


class WebcamSource(CameraSource):
    """A live camera (OpenCV index), timed by the clock at each grab.

    A thread reads the camera as it delivers; the detector takes the newest image, and an
    image still waiting when a newer one comes is dropped and counted (``counts``), so the
    hands are never older than one detection.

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
        # the newest image only: a camera does not wait, so a stale one is dropped (counted)
        worker = self._start_worker(newest_only=True)
        self._stop_grab()
        stop = threading.Event()
        grab = threading.Thread(target=self._grab, args=(worker, stop), daemon=True, name="camera-grab")
        self._grabbing = (grab, stop)
        close_at_exit(self)
        grab.start()
        try:
            while True:
                yield self.frame_from_detection(worker.get())
        finally:
            self._stop_grab()
            if self._worker is worker:
                self._stop_worker()

    def _grab(self, worker: DetectorThread, stop: threading.Event) -> None:
        """Read the camera as it delivers (its own thread), handing each image to the detector."""
        try:
            cv2 = _cv2()
            t0 = time.monotonic()
            n = 0
            last_ok = time.monotonic()
            while not stop.is_set():
                ok, img = (False, None) if self._cap is None else self._cap.read()
                now = time.monotonic()
                captured = time.perf_counter()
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
                worker.submit(self.shot(img, now - t0, n, captured))
                n += 1
        except Exception as e:  # raised again, in order, by the consumer's next frame
            worker.fail(e)

    def _stop_grab(self) -> None:
        grabbing, self._grabbing = getattr(self, "_grabbing", None), None
        if grabbing is not None:
            grab, stop = grabbing
            stop.set()
            if grab is not threading.current_thread():
                grab.join(self.timeout_s + 1.0)

    def close(self) -> None:
        """Stop reading, then release the camera and the detector."""
        self._stop_grab()
        cap, self._cap = getattr(self, "_cap", None), None
        if cap is not None:
            cap.release()
        super().close()


def open_video(spec: SourceSpec) -> VideoSource:
    """The video ``spec.file``, its hands detected with the spec's camera, model, width and complexity."""
    if not spec.file:
        raise ConfigError("--source video needs --file VIDEO", "--file")
    return VideoSource(spec.file, spec.camera, spec.model, spec.width, spec.realtime, spec.complexity)


def open_webcam(spec: SourceSpec) -> WebcamSource:
    """Webcam ``spec.index``, its hands detected with the spec's camera, model, width and complexity."""
    return WebcamSource(
        spec.index, spec.camera, spec.model, spec.width or 640, reconnect=spec.reconnect, complexity=spec.complexity
    )


# the entry points gesturefsm.sources:video and :webcam
VIDEO = SourceKind(open_video, camera=True)
WEBCAM = SourceKind(open_webcam, camera=True)
