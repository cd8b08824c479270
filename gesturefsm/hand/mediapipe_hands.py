"""MediaPipe Hands as a landmark detector: the legacy ``solutions.hands`` or the Tasks API.

Wheels up to 0.10.21 bundle the palm and landmark models, so the legacy solution works
offline. Later wheels dropped them: the Tasks API then needs a ``hand_landmarker.task``
file (``--mp-model FILE``), which nothing here downloads. The two name handedness
differently (measured on shared/data/video/hand.mp4, a right hand filmed unmirrored: the
legacy solution says "Left", as its docs say it assumes a selfie view; the Tasks API says
"Right"), so each detector states its convention and :func:`~gesturefsm.hand.camera.side_of`
reads it.
"""

from __future__ import annotations

import contextlib
import os
import threading
from pathlib import Path
from typing import Protocol
from collections.abc import Iterator

import numpy as np

from gesturefsm.errors import ConfigError, DeviceError
from gesturefsm.hand.camera import Landmarks

NO_MODEL_HINT = (
    "this mediapipe ({version}) has no bundled hand model (the legacy solutions.hands "
    "left the wheels after 0.10.21): pass --mp-model hand_landmarker.task, or "
    "pip install 'mediapipe<=0.10.21'"
)

# the C++ side logs through glog and TFLite prints to stderr: keep our one-line contract
os.environ.setdefault("GLOG_minloglevel", "2")
os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")


_QUIET = threading.Lock()
_quiet_depth = 0
_quiet_saved: int | None = None


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Silence file descriptor 2 (native libraries' banners) for the duration.

    File descriptors are the process's, not a thread's: the decoder and the detector's
    thread both silence it, so the first to enter saves it and the last to leave restores
    it (two saving and restoring in turn could leave it silenced for good)."""
    global _quiet_depth, _quiet_saved
    with _QUIET:
        if _quiet_depth == 0:
            try:
                _quiet_saved = os.dup(2)
                with open(os.devnull, "w") as null:
                    os.dup2(null.fileno(), 2)
            except OSError:
                _quiet_saved = None
        _quiet_depth += 1
    try:
        yield
    finally:
        with _QUIET:
            _quiet_depth -= 1
            if _quiet_depth == 0 and _quiet_saved is not None:
                os.dup2(_quiet_saved, 2)
                os.close(_quiet_saved)
                _quiet_saved = None


def import_mediapipe():
    """The mediapipe module, or a :class:`DeviceError` naming the install command."""
    try:
        with quiet_stderr():
            import mediapipe
    except ImportError:
        from gesturefsm.install import extra

        raise DeviceError(f"camera sources need MediaPipe: {extra('webcam')}") from None
    return mediapipe


class HandDetector(Protocol):
    """Landmarks of the hands in one RGB image (``(H, W, 3)`` uint8) at ``t_ms``."""

    label_assumes_mirrored: bool
    name: str

    def detect(self, rgb: np.ndarray, t_ms: int) -> list[Landmarks]:
        """The landmarks of each hand found in ``rgb`` (H, W, 3) uint8 at ``t_ms`` (ms)."""

    def close(self) -> None:
        """Release the detector."""


def _array(landmarks) -> np.ndarray:
    return np.array([(p.x, p.y, p.z) for p in landmarks], dtype=float)


class LegacyDetector:
    """``mediapipe.solutions.hands`` in tracking mode (palm detection only when a hand is lost)."""

    label_assumes_mirrored = True

    def __init__(
        self, mp, max_hands: int = 2, complexity: int = 1, min_detection: float = 0.5, min_tracking: float = 0.5
    ):
        self.name = f"mediapipe {mp.__version__} solutions.hands (complexity {complexity})"
        with quiet_stderr():
            self._hands = mp.solutions.hands.Hands(
                static_image_mode=False,
                max_num_hands=max_hands,
                model_complexity=complexity,
                min_detection_confidence=min_detection,
                min_tracking_confidence=min_tracking,
            )
        self._first = True

    def detect(self, rgb: np.ndarray, t_ms: int) -> list[Landmarks]:
        """The landmarks of each hand ``solutions.hands`` finds in ``rgb`` (``t_ms`` unused)."""
        if self._first:  # the first call builds the graph and prints TFLite's banner
            self._first = False
            with quiet_stderr():
                r = self._hands.process(rgb)
        else:
            r = self._hands.process(rgb)
        if not r.multi_hand_landmarks:
            return []
        out = []
        for img, world, hd in zip(r.multi_hand_landmarks, r.multi_hand_world_landmarks, r.multi_handedness):
            c = hd.classification[0]
            out.append(Landmarks(_array(world.landmark), _array(img.landmark), c.label, float(c.score), True))
        return out

    def close(self) -> None:
        """Release the ``solutions.hands`` graph."""
        self._hands.close()


class TasksDetector:
    """The Tasks API's ``HandLandmarker`` in video mode, from a ``.task`` model file."""

    label_assumes_mirrored = False

    def __init__(
        self, mp, model: str | Path, max_hands: int = 2, min_detection: float = 0.5, min_tracking: float = 0.5
    ):
        path = Path(model)
        if not path.is_file():
            raise ConfigError("no such MediaPipe model file (a hand_landmarker.task)", str(path))
        from mediapipe.tasks.python import BaseOptions, vision

        self._mp = mp
        self.name = f"mediapipe {mp.__version__} tasks HandLandmarker ({path.name})"
        opts = vision.HandLandmarkerOptions(
            base_options=BaseOptions(model_asset_path=str(path)),
            running_mode=vision.RunningMode.VIDEO,
            num_hands=max_hands,
            min_hand_detection_confidence=min_detection,
            min_tracking_confidence=min_tracking,
        )
        try:
            with quiet_stderr():
                self._lm = vision.HandLandmarker.create_from_options(opts)
        except (RuntimeError, ValueError) as e:
            raise ConfigError(f"not a usable hand_landmarker model: {str(e).splitlines()[0]}", str(path)) from None
        self._last_ms = -1
        self._first = True

    def detect(self, rgb: np.ndarray, t_ms: int) -> list[Landmarks]:
        """The landmarks of each hand the Tasks landmarker finds in ``rgb`` at ``t_ms`` (ms; made
        increasing, as its video mode needs)."""
        t_ms = max(int(t_ms), self._last_ms + 1)  # the video mode needs increasing timestamps
        self._last_ms = t_ms
        image = self._mp.Image(image_format=self._mp.ImageFormat.SRGB, data=np.ascontiguousarray(rgb))
        if self._first:
            self._first = False
            with quiet_stderr():
                r = self._lm.detect_for_video(image, t_ms)
        else:
            r = self._lm.detect_for_video(image, t_ms)
        return [
            Landmarks(_array(w), _array(i), h[0].category_name, float(h[0].score), False)
            for i, w, h in zip(r.hand_landmarks, r.hand_world_landmarks, r.handedness)
        ]

    def close(self) -> None:
        """Release the Tasks landmarker."""
        self._lm.close()


def open_detector(model: str | Path | None = None, max_hands: int = 2, complexity: int = 1) -> HandDetector:
    """The Tasks API when ``model`` names a ``.task`` file, else the legacy solution; a clear
    :class:`DeviceError` when mediapipe is missing or has neither."""
    mp = import_mediapipe()
    if model is not None:
        return TasksDetector(mp, model, max_hands)
    solutions = getattr(mp, "solutions", None)
    if solutions is None or not hasattr(solutions, "hands"):
        raise DeviceError(NO_MODEL_HINT.format(version=getattr(mp, "__version__", "?")))
    return LegacyDetector(mp, max_hands, complexity)


def bundled_task_file(dest: str | Path) -> Path:
    """Assemble a ``hand_landmarker.task`` from the models a legacy wheel bundles.

    A task file is a zip of ``hand_detector.tflite`` and ``hand_landmarks_detector.tflite``;
    the legacy wheels ship both models, so the Tasks path can run offline (and be tested)
    without downloading Google's file."""
    import zipfile

    mp = import_mediapipe()
    modules = Path(mp.__file__).parent / "modules"
    palm = modules / "palm_detection" / "palm_detection_full.tflite"
    landmark = modules / "hand_landmark" / "hand_landmark_full.tflite"
    if not (palm.is_file() and landmark.is_file()):
        raise DeviceError(NO_MODEL_HINT.format(version=mp.__version__))
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(dest, "w") as z:
        z.write(palm, "hand_detector.tflite")
        z.write(landmark, "hand_landmarks_detector.tflite")
    return dest
