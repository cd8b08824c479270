"""A kinematic hand: joint angles and a palm pose in, a Leap-style skeleton out.

Pose parameters are an array ``(5, 4)`` in degrees, one row per finger:
- fingers 1-4: ``(abduction, mcp, pip, dip)``: abduction turns the finger in the
  palm plane towards the thumb side; flexions bend towards the palm's inner side;
- thumb (row 0): ``(spread, opposition, mcp, ip)``: spread turns the thumb from
  pointing sideways (0) towards pointing forward (90); opposition tilts it towards
  the palm; mcp and ip curl it across the palm.

Local hand axes: u forward (palm direction), v sideways towards the thumb, w the
palm normal (towards the palm's inner side). Lengths are for an average adult
hand and scale with ``scale``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

# (u, v) of the mcp and carp joints, metres, relative to the palm centre
_MCP = np.array([[-0.020, 0.028], [0.040, 0.022], [0.042, 0.002], [0.038, -0.016], [0.032, -0.033]])
_CARP = np.array([[-0.020, 0.028], [-0.028, 0.012], [-0.025, 0.002], [-0.022, -0.010], [-0.020, -0.020]])
# proximal, intermediate, distal (for the thumb: the anatomical metacarpal, proximal, distal)
_PHALANGES = np.array(
    [[0.046, 0.032, 0.024], [0.040, 0.023, 0.017], [0.045, 0.027, 0.018], [0.042, 0.026, 0.018], [0.033, 0.019, 0.017]]
)
_WRIST = np.array([-0.065, 0.0, 0.0])
_ELBOW = np.array([-0.300, 0.0, 0.020])


@dataclass(frozen=True)
class HandGeometry:
    """Bone lengths and joint offsets of one hand, scaled."""

    scale: float = 1.0

    @property
    def mcp(self) -> np.ndarray:
        """The (u, v) of each finger's mcp joint relative to the palm centre (5, 2), m, scaled."""
        return _MCP * self.scale

    @property
    def carp(self) -> np.ndarray:
        """The (u, v) of each finger's carp joint relative to the palm centre (5, 2), m, scaled."""
        return _CARP * self.scale

    @property
    def phalanges(self) -> np.ndarray:
        """Each finger's three moving bone lengths (5, 3), m, scaled."""
        return _PHALANGES * self.scale


def bone_dirs_local(params: np.ndarray) -> np.ndarray:
    """Local (u, v, w) directions of the three moving bones of each finger, ``(5, 3, 3)``."""
    p = np.radians(params)
    out = np.empty((5, 3, 3))
    # fingers: base axis turned by abduction in the u-v plane, then flexed towards w
    a = p[1:, 0]
    cum = np.cumsum(p[1:, 1:], axis=1)  # (4, 3)
    base_u, base_v = np.cos(a), np.sin(a)
    c, s = np.cos(cum), np.sin(cum)
    out[1:, :, 0] = c * base_u[:, None]
    out[1:, :, 1] = c * base_v[:, None]
    out[1:, :, 2] = s
    # thumb: spread from sideways (v) towards forward (u), tilted towards w by opposition,
    # then curled in the plane spanned by the base and the direction across the palm
    spread, opp, mcp, ip = p[0]
    b0 = np.array([np.sin(spread) * np.cos(opp), np.cos(spread) * np.cos(opp), np.sin(opp)])
    across = np.array([0.0, -1.0, 0.6])
    m = across - (across @ b0) * b0
    m /= math.sqrt(m @ m)
    phis = np.array([0.0, mcp, mcp + ip])
    out[0] = np.cos(phis)[:, None] * b0 + np.sin(phis)[:, None] * m
    return out


def skeleton_local(params: np.ndarray, geom: HandGeometry) -> np.ndarray:
    """Joints ``(5, 5, 3)`` in local hand axes for the given pose parameters."""
    dirs = bone_dirs_local(params)
    joints = np.zeros((5, 5, 3))
    joints[:, 0, :2] = geom.carp
    joints[:, 1, :2] = geom.mcp
    joints[0, 1, 2] = 0.010 * geom.scale
    joints[0, 0] = joints[0, 1]
    steps = dirs * geom.phalanges[:, :, None]
    joints[:, 2:] = joints[:, 1:2] + np.cumsum(steps, axis=1)
    return joints


def hand_axes(direction: np.ndarray, normal: np.ndarray, side: str) -> np.ndarray:
    """Rotation ``(3, 3)`` whose columns are the local u, v, w axes in the sensor frame."""
    d = direction / math.sqrt(direction @ direction)  # math: np.linalg.norm costs ~5 us a call
    n = normal - (normal @ d) * d
    n /= math.sqrt(n @ n)
    lat = np.array((d[1] * n[2] - d[2] * n[1], d[2] * n[0] - d[0] * n[2], d[0] * n[1] - d[1] * n[0]))
    if side == "left":
        lat = -lat
    return np.column_stack((d, lat, n))


def to_sensor(local: np.ndarray, palm: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Local points ``(..., 3)`` -> sensor frame."""
    return palm + local @ axes.T


def solve_tips(
    params: np.ndarray, geom: HandGeometry, fingers: list[int], target: np.ndarray, free: dict[int, list[int]]
) -> np.ndarray:
    """Adjust the ``free`` parameter columns of ``fingers`` so their tips meet ``target`` (local).

    Used to build touching poses (pinch, italian) for any hand size.
    """
    params = params.astype(float).copy()
    idx = [(f, k) for f in fingers for k in free[f]]

    def residual(x):
        p = params.copy()
        for (f, k), v in zip(idx, x):
            p[f, k] = v
        tips = skeleton_local(p, geom)[fingers, 4]
        miss = ((tips - target) / geom.scale).ravel() * 100
        return np.concatenate((miss, 0.002 * (x - x0)))  # small pull towards the start pose

    x0 = np.clip([params[f, k] for f, k in idx], -29.9, 119.9)
    sol = least_squares(residual, x0, bounds=(-30, 120))
    for (f, k), v in zip(idx, sol.x):
        params[f, k] = v
    return params
