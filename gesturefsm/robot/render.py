"""See the robot without a display: pybullet's CPU renderer (TinyRenderer) draws the scene.

A :class:`SceneCamera` looks at the scene from a declared pose; :class:`Recorder` is an
observer of the live loop that keeps a frame every ``1 / fps`` simulated seconds and writes
them as a GIF (Pillow) or an MP4 (OpenCV), and the last one as a PNG. It only reads the
simulation: nothing it does moves the arm.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError, DeviceError, OptionError

SUFFIXES = (".gif", ".mp4", ".png")


@dataclass(frozen=True)
class SceneCamera:
    """Where the picture is taken from: orbiting ``target`` (base frame, metres)."""

    target: tuple[float, float, float] = (0.45, 0.0, 0.15)
    distance_m: float = 1.6
    yaw_deg: float = 50.0
    pitch_deg: float = -30.0
    width: int = 480
    height: int = 360
    fov_deg: float = 50.0

    def image(self, sim) -> np.ndarray:
        """An RGB image ``(height, width, 3)`` uint8 of ``sim`` (a pybullet Simulation) now."""
        import pybullet as p

        view = p.computeViewMatrixFromYawPitchRoll(
            self.target, self.distance_m, self.yaw_deg, self.pitch_deg, 0.0, 2, physicsClientId=sim.cid
        )
        proj = p.computeProjectionMatrixFOV(self.fov_deg, self.width / self.height, 0.05, 10.0, physicsClientId=sim.cid)
        _, _, rgba, _, _ = p.getCameraImage(
            self.width, self.height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=sim.cid
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3].copy()


def check_output(path: str | Path, what: str) -> Path:
    """``path`` as an image or video output, or a :class:`ConfigError` naming the flag."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise ConfigError(f"{path}: write .gif or .mp4 (a video) or .png (one image)", what)
    if path.suffix.lower() == ".mp4":
        try:
            import cv2  # noqa: F401
        except ImportError:
            from gesturefsm.install import extra

            raise DeviceError(f"an .mp4 needs OpenCV: {extra('webcam')} (or write a .gif)") from None
    else:
        try:
            import PIL  # noqa: F401
        except ImportError:
            raise DeviceError(f"a {path.suffix} needs Pillow: pip install pillow") from None
    return path


class Recorder:
    """Keeps frames of a run (an observer of :class:`~gesturefsm.machine.engine.Engine` ticks) of a
    :class:`~gesturefsm.robot.robot.Robot` that can draw its scene (its ``picture``)."""

    def __init__(self, robot, camera: SceneCamera | None = None, fps: float = 10.0, keep_all: bool = True):
        if robot.picture is None:
            raise OptionError("video", "pictures need the simulated robot (this backend has no scene to draw)")
        self.picture, self.camera, self.period = robot.picture, camera or SceneCamera(), 1.0 / fps
        self.keep_all = keep_all
        self.frames: list[np.ndarray] = []
        self.last: np.ndarray | None = None
        self._next = 0.0

    def __call__(self, tick) -> None:
        if self.keep_all and tick.t + 1e-9 >= self._next:
            self._next = tick.t + self.period
            self.frames.append(self.picture(self.camera))

    def finish(self) -> None:
        """The scene at the end of the run (called before the simulation closes)."""
        self.last = self.picture(self.camera)

    def write_video(self, path: str | Path) -> Path:
        """The kept frames as a GIF or an MP4 at the recorder's rate."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not self.frames:
            raise ConfigError("no frames to write: the run ended before its first tick", str(path))
        if path.suffix.lower() == ".mp4":
            import cv2

            h, w = self.frames[0].shape[:2]
            out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 1.0 / self.period, (w, h))
            for f in self.frames:
                out.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
            out.release()
        else:
            from PIL import Image

            images = [Image.fromarray(f) for f in self.frames]
            images[0].save(
                path, save_all=True, append_images=images[1:], duration=int(self.period * 1000), loop=0, optimize=True
            )
        return path


def write_png(image: np.ndarray, path: str | Path) -> Path:
    """One RGB image as a PNG."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
    return path
