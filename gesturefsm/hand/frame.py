"""Hand frames in SI units: what a Leap Motion frame holds, nothing more.

Glossary (used across the package)
- Sensor frame: the Leap's axes, origin at the device, x right, y up, z towards the
  user; metres and seconds everywhere (the Leap itself reports millimetres).
- ``joints``: array ``(5, 5, 3)`` = (finger, joint, xyz). Fingers 0 thumb .. 4 pinky;
  joints 0 carp (metacarpal base), 1 mcp, 2 pip, 3 dip, 4 tip. A missing joint is NaN
  (real data: mmhgr has no carp). Bone b runs from joint b to joint b + 1, so bones
  are 0 metacarpal, 1 proximal, 2 intermediate, 3 distal. As in the Leap model the
  thumb's metacarpal has zero length.
- ``palm_direction`` points from the palm towards the fingers, ``palm_normal`` out
  of the palm's inner side (down for a flat hand over the sensor).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
JOINTS = ("carp", "mcp", "pip", "dip", "tip")
BONES = ("metacarpal", "proximal", "intermediate", "distal")
SIDES = ("left", "right")
# the one table of directions in the sensor frame (a person's view over a Leap): swipes,
# steps and detector axes are all spelled from it
DIRECTIONS = {
    "left": (-1, 0, 0),
    "right": (1, 0, 0),
    "up": (0, 1, 0),
    "down": (0, -1, 0),
    "forward": (0, 0, -1),
    "back": (0, 0, 1),
}
AXIS_NAMES = {"x": "right", "-x": "left", "y": "up", "-y": "down", "z": "back", "-z": "forward"}

_NAN3 = np.full(3, np.nan)
UNIT_TOL = 0.1  # palm normal and direction are unit vectors (real data: within 1e-6)
ORTHO_TOL = 0.1  # |cos| between them (real data: below 2e-6); 0.1 is 84 degrees
MAX_BONE_M = 0.12  # no human finger bone is this long (the longest metacarpal is about 0.08 m)


@dataclass(slots=True)
class Hand:
    """One tracked hand in one frame (sensor frame, metres, m/s)."""

    id: int
    side: str
    confidence: float
    palm_position: np.ndarray
    palm_normal: np.ndarray
    palm_direction: np.ndarray
    joints: np.ndarray
    palm_velocity: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    wrist: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    elbow: np.ndarray = field(default_factory=lambda: _NAN3.copy())

    def problems(self) -> list[str]:
        """What makes this hand unusable (empty when it is fine).

        Only carp, wrist, elbow and velocity may be missing; everything the
        features need must be finite.
        """
        out = []
        if self.side not in SIDES:
            out.append(f"side {self.side!r} is not left/right")
        if not (0.0 <= self.confidence <= 1.0):
            out.append(f"confidence {self.confidence!r} outside 0..1")
        for name in ("palm_position", "palm_normal", "palm_direction"):
            v = getattr(self, name)
            if v.shape != (3,) or not np.isfinite(v).all():
                out.append(f"{name} is not a finite 3-vector")
        if self.joints.shape != (5, 5, 3):
            out.append(f"joints has shape {self.joints.shape}, expected (5, 5, 3)")
        elif not np.isfinite(self.joints[:, 1:]).all():
            bad = [FINGERS[f] for f in range(5) if not np.isfinite(self.joints[f, 1:]).all()]
            out.append(f"finger joints missing or not finite: {', '.join(bad)}")
        for name in ("palm_velocity", "wrist", "elbow"):
            v = getattr(self, name)
            if np.isinf(v).any():
                out.append(f"{name} is infinite")
        return out

    def geometry_problems(self) -> list[str]:
        """What makes a hand of finite numbers impossible: a palm normal or direction that is not
        a unit vector (zero, degenerate), the two not orthogonal, a bone longer than any hand's.
        Call on a hand without :meth:`problems`."""
        out = []
        n, d = self.palm_normal, self.palm_direction
        ln, ld = float(np.sqrt(n @ n)), float(np.sqrt(d @ d))
        for name, length in (("palm_normal", ln), ("palm_direction", ld)):
            if abs(length - 1.0) > UNIT_TOL:
                out.append(f"{name} has length {length:.3g}, not 1")
        if not out and abs(float(n @ d)) / (ln * ld) > ORTHO_TOL:
            out.append(f"palm_normal and palm_direction are not orthogonal (cos {float(n @ d) / (ln * ld):.2f})")
        v = self.joints[:, 1:] - self.joints[:, :-1]
        with np.errstate(invalid="ignore"):
            length = np.sqrt(np.einsum("fbk,fbk->fb", v, v))
        long = np.argwhere(length > MAX_BONE_M)  # NaN (a missing carp) compares false
        if len(long):
            f, b = long[0]
            out.append(f"{FINGERS[f]} {BONES[b]} bone is {length[f, b]:.2f} m long (limit {MAX_BONE_M})")
        return out

    @property
    def tips(self) -> np.ndarray:
        """Fingertip positions, ``(5, 3)``."""
        return self.joints[:, 4]


@dataclass(slots=True)
class Frame:
    """Everything the tracker saw at one instant.

    ``independent`` marks frames of a "static" file: samples of a pose with no
    time order, so nothing (velocity, filters) may carry over between them.
    """

    timestamp: float
    hands: tuple[Hand, ...] = ()
    id: int = 0
    independent: bool = False
    label: str | None = None  # ground truth when the source knows it (synthetic, recordings)
    # a camera source's picture (RGB, (H, W, 3) uint8) and each hand's 21 image landmarks (side ->
    # (21, 2) pixels), for observers that show what the camera saw; None from every other source
    image: np.ndarray | None = field(default=None, compare=False, repr=False)
    pixels: dict | None = field(default=None, compare=False, repr=False)
