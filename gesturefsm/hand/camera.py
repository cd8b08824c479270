"""From a camera's 21 hand landmarks (MediaPipe's) to our :class:`Hand`, in sensor axes.

Conventions (docs/camera.md):
- Camera axes are OpenCV's: x right in the image, y down, z out of the lens; MediaPipe's
  world landmarks use the same axes, in metres, about the hand's own centre.
- The camera stands in for the Leap. ``desk`` (in front of the user, facing them): the
  optical axis plays the Leap's "up", so a palm facing the camera is a palm facing the
  sensor and fingers pointing up in the image point forward (-z), as over a Leap.
  ``above`` (looking down, the image's top away from the user): the camera sees the back
  of the hand, and a palm facing the desk is a palm facing down over a Leap. Both are
  rotations (no reflection), so a right hand stays a right hand.
- ``mirrored``: the image is a selfie view, flipped left-right before the detector saw it.
  Its geometry is a reflection, undone here; handedness is read accordingly (the
  detector says which convention its labels assume).
- Absolute position: where the hand is in the image, at a depth from its apparent size
  (a pinhole camera of ``hfov_deg``; ``hand_size_m``, the user's wrist to middle-finger
  knuckle, scales the detector's metric hand; then the one translation that projects
  it onto the image landmarks). The point ``distance_m`` in front of the lens maps to the
  interaction box centre, so the usual workspace mapping works unchanged. Depth from
  size is coarse: a hand 20% smaller than declared reads 20% further away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.hand.frame import Hand

# landmark of each of our joints (finger, joint): carp, mcp, pip, dip, tip. The thumb's
# metacarpal has zero length at the CMC joint, as in the Leap's model; the other
# metacarpals run from the wrist to the knuckles.
JOINT_LANDMARKS = np.array(
    [[1, 1, 2, 3, 4], [0, 5, 6, 7, 8], [0, 9, 10, 11, 12], [0, 13, 14, 15, 16], [0, 17, 18, 19, 20]]
)
WRIST, INDEX_MCP, MIDDLE_MCP, PINKY_MCP = 0, 5, 9, 17
_KNUCKLES = (5, 9, 13, 17)
PALM_FROM_WRIST = 0.6  # the palm centre sits this far from the wrist to the knuckles (our hand model: 0.61)

# camera axes -> sensor axes (rows: sensor x, y, z in camera coordinates)
PLACEMENTS = {
    "desk": np.array([[-1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]),
    "above": np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),
}
BOX_CENTER = np.array([0.0, 0.2, 0.0])  # the interaction box centre (robot/mapping.py's default)
# which landmarks give the hand's shape (bench/video.py compares them on the real video)
SHAPES = ("image", "world")
AVERAGE_HAND_M = 0.095  # wrist to middle-finger knuckle of an average adult hand (MediaPipe's model: ~0.09)


@dataclass(frozen=True)
class CameraConfig:
    """Where the camera is and what it sees; see the module docstring."""

    placement: str = "desk"
    mirrored: bool = False
    hfov_deg: float = 60.0
    hand_size_m: float = AVERAGE_HAND_M
    distance_m: float = 0.5
    shape: str = "image"
    box_center: np.ndarray = field(default_factory=lambda: BOX_CENTER.copy())

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ConfigError(f"camera shape {self.shape!r} is not one of {', '.join(SHAPES)}", "shape")
        if self.placement not in PLACEMENTS:
            raise ConfigError(f"camera placement {self.placement!r} is not one of {', '.join(PLACEMENTS)}", "placement")
        for name, lo, hi in (("hfov_deg", 10.0, 170.0), ("hand_size_m", 0.03, 0.3), ("distance_m", 0.05, 5.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ConfigError(f"camera {name} must be a number in {lo}..{hi}, got {v!r}", name)

    @property
    def rotation(self) -> np.ndarray:
        """Camera -> sensor axes."""
        return PLACEMENTS[self.placement]

    def focal_px(self, width: int) -> float:
        """The pinhole focal length in pixels for an image ``width`` pixels wide."""
        return 0.5 * width / math.tan(math.radians(self.hfov_deg) / 2)


@dataclass(frozen=True)
class Landmarks:
    """One detected hand, as a detector gives it.

    ``world`` (21, 3): metres about the hand's centre, camera axes. ``image`` (21, 3):
    x and y normalised by the image's width and height, z relative depth (unused).
    ``label`` is the detector's "Left"/"Right"; ``label_assumes_mirrored`` says whether
    the detector named it as if the image were a selfie view (MediaPipe's legacy
    solution does; its Tasks API does not)."""

    world: np.ndarray
    image: np.ndarray
    label: str
    score: float
    label_assumes_mirrored: bool


def side_of(lm: Landmarks, mirrored: bool) -> str:
    """The hand's true side: the detector's label, swapped when its convention and the image differ."""
    label = lm.label.lower()
    if label not in ("left", "right"):
        return "?"
    if lm.label_assumes_mirrored != mirrored:
        label = "right" if label == "left" else "left"
    return label


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else np.full(3, np.nan)


def palm_axes(
    joints_wrist: np.ndarray, index_mcp: np.ndarray, middle_mcp: np.ndarray, pinky_mcp: np.ndarray, side: str
) -> tuple[np.ndarray, np.ndarray]:
    """(normal, direction) of a palm from its wrist and three knuckles (any right-handed axes).

    The normal points out of the palm's inner side; direction from the wrist towards the
    middle knuckle, made orthogonal to the normal. A degenerate palm gives NaN, which the
    sanitizer drops."""
    across = np.cross(index_mcp - joints_wrist, pinky_mcp - joints_wrist)
    normal = _unit(across if side == "right" else -across)
    d = middle_mcp - joints_wrist
    direction = _unit(d - (d @ normal) * normal)
    return normal, direction


def landmarks_to_hand(lm: Landmarks, cfg: CameraConfig, width: int, height: int, hand_id: int) -> Hand:
    """One detection -> a :class:`Hand` in sensor axes (metres): joints, palm pose, side, confidence.

    Velocity is left unknown (NaN): the feature stage differentiates successive positions
    (after the One Euro filter, which camera sources turn on by default)."""
    image = np.asarray(lm.image, float).reshape(21, 3)
    u = image[:, 0] * width
    v = image[:, 1] * height
    if cfg.shape == "world":
        world = np.asarray(lm.world, float).reshape(21, 3).copy()
    else:  # the image landmarks as a shape: pixels, with depth on the x scale (MediaPipe's)
        world = np.column_stack((u, v, image[:, 2] * width))
        world -= world.mean(0)
    if cfg.mirrored:  # undo the selfie view's reflection, so the geometry is the real hand's
        world[:, 0] = -world[:, 0]
        u = width - u
    side = side_of(lm, cfg.mirrored)
    # the user's hand is hand_size_m from wrist to middle knuckle; the detector's may differ
    k = cfg.hand_size_m / max(float(np.linalg.norm(world[MIDDLE_MCP] - world[WRIST])), 1e-9)
    world *= k
    # the translation T that puts the metric hand where the image sees it: for each landmark
    # (u - cx)(Z + Tz) = f (X + Tx), likewise for v; linear in T, least squares over all 21
    f = cfg.focal_px(width)
    du, dv = u - width / 2, v - height / 2
    X, Y, Z = world[:, 0], world[:, 1], world[:, 2]
    zeros, ones = np.zeros(21), np.ones(21)
    A = np.vstack((np.column_stack((f * ones, zeros, -du)), np.column_stack((zeros, f * ones, -dv))))
    b = np.concatenate((du * Z - f * X, dv * Z - f * Y))
    T = np.linalg.lstsq(A, b, rcond=None)[0]
    palm_w = world[WRIST] + PALM_FROM_WRIST * (world[list(_KNUCKLES)].mean(0) - world[WRIST])
    palm_cam = palm_w + T
    R = cfg.rotation
    anchor = np.array([0.0, 0.0, cfg.distance_m])
    palm = R @ (palm_cam - anchor) + cfg.box_center
    points = (world - palm_w) @ R.T + palm  # (21, 3) sensor axes
    joints = points[JOINT_LANDMARKS]
    normal, direction = palm_axes(points[WRIST], points[INDEX_MCP], points[MIDDLE_MCP], points[PINKY_MCP], side)
    return Hand(
        hand_id, side, float(min(max(lm.score, 0.0), 1.0)), palm, normal, direction, joints, wrist=points[WRIST].copy()
    )


def hand_to_landmarks(
    hand: Hand, cfg: CameraConfig, width: int, height: int, label_assumes_mirrored: bool = True
) -> Landmarks:
    """The inverse: what an ideal detector would report for ``hand`` (for tests and the docs).

    Needs the hand's wrist and finger joints; the thumb's CMC is its carp joint. World
    landmarks come out at the hand's true size, so the round trip is exact (up to the
    weak-perspective depth) when ``cfg.hand_size_m`` is this hand's own."""
    R = cfg.rotation
    anchor = np.array([0.0, 0.0, cfg.distance_m])
    pts = np.empty((21, 3))
    pts[WRIST] = hand.wrist
    for f in range(5):
        for j in range(5):
            idx = JOINT_LANDMARKS[f, j]
            if not (f > 0 and j == 0):
                pts[idx] = hand.joints[f, j]
    cam = (pts - cfg.box_center) @ R + anchor  # sensor -> camera (R is orthonormal)
    fpx = cfg.focal_px(width)
    u = cam[:, 0] / cam[:, 2] * fpx + width / 2
    v = cam[:, 1] / cam[:, 2] * fpx + height / 2
    world = cam - cam.mean(0)
    if cfg.mirrored:
        world[:, 0] = -world[:, 0]
        u = width - u
    # image depth: relative to the wrist, on the x scale, at the hand's mean depth (weak perspective)
    z_img = (cam[:, 2] - cam[WRIST, 2]) * fpx / cam[:, 2].mean()
    image = np.column_stack((u / width, v / height, z_img / width))
    label = hand.side
    if label_assumes_mirrored != cfg.mirrored:
        label = "right" if label == "left" else "left"
    return Landmarks(world, image, label.capitalize(), hand.confidence, label_assumes_mirrored)
