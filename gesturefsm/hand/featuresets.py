"""Fixed feature vectors for learned models: the author's "version 1" (57) and "all defined" (87).

- ``author_v1``: the 57 columns of shared/data/author-features (its README):
  0-1 wrist-to-palm angles minus hand-direction angles (pitch, yaw); 2-41 bone-chain
  angle differences at column 2 + 8*finger + 2*bone + k (k 0 pitch, 1 yaw; previous
  link minus this bone, the previous link of a metacarpal being the hand direction);
  42-56 distances in mm over the pairs of [thumb..pinky tip, palm] in
  ``itertools.combinations`` order. Like the author's code, angles are *not* wrapped.
- ``all_defined``: the thesis's 87 values (5.6): the 42 wrapped angle differences
  ``ed.*`` and the 45 pairwise distances, over hand size, among the 10 points
  [thumb..pinky tip, thumb..pinky dip]. The thesis does not say which 10 points its
  45 distances use; the tips and the distal joints are our reading of "fingertip
  difference combinations".
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from gesturefsm.hand.features import (
    FEATURE_INDEX,
    I_HAND_SIZE,
    S_DIR_WRIST,
    S_ED,
    S_ED_WRIST,
    S_PALM,
    S_PITCH,
    S_TIPS,
    S_YAW,
    pitch_yaw,
)
from gesturefsm.hand.frame import BONES, FINGERS

_V1_PAIRS = tuple(combinations(range(6), 2))
_V1_A = np.array([a for a, _ in _V1_PAIRS])
_V1_B = np.array([b for _, b in _V1_PAIRS])
_POINTS6 = list(FINGERS) + ["palm"]
AUTHOR_V1_NAMES = (
    ["v1.wrist.pitch", "v1.wrist.yaw"]
    + [f"v1.{f}.{b}.{k}" for f in FINGERS for b in BONES for k in ("pitch", "yaw")]
    + [f"v1.dist_mm.{_POINTS6[a]}_{_POINTS6[b]}" for a, b in _V1_PAIRS]
)
_POINTS10 = [f"{f}_tip" for f in FINGERS] + [f"{f}_dip" for f in FINGERS]
_AD_PAIRS = tuple(combinations(range(10), 2))
_AD_A = np.array([a for a, _ in _AD_PAIRS])
_AD_B = np.array([b for _, b in _AD_PAIRS])
ALL_DEFINED_NAMES = (
    ["ed.wrist.pitch", "ed.wrist.yaw"]
    + [f"ed.{f}.{b}.{k}" for f in FINGERS for b in BONES for k in ("pitch", "yaw")]
    + [f"distn10.{_POINTS10[a]}_{_POINTS10[b]}" for a, b in _AD_PAIRS]
)
_HP, _HY = FEATURE_INDEX["hand.pitch"], FEATURE_INDEX["hand.yaw"]


def author_v1(values: np.ndarray) -> np.ndarray:
    """The author's 57 features from processed-frame rows ``(N, F)`` (or one row ``(F,)``) -> ``(N, 57)``."""
    x = np.atleast_2d(values)
    n = len(x)
    hp, hy = x[:, _HP], x[:, _HY]
    wp, wy = pitch_yaw(x[:, S_DIR_WRIST])
    pitch = x[:, S_PITCH].reshape(n, 5, 4)
    yaw = x[:, S_YAW].reshape(n, 5, 4)
    prev_p = np.concatenate((np.repeat(hp[:, None, None], 5, 1), pitch[:, :, :3]), axis=2)
    prev_y = np.concatenate((np.repeat(hy[:, None, None], 5, 1), yaw[:, :, :3]), axis=2)
    ed = np.stack((prev_p - pitch, prev_y - yaw), axis=-1).reshape(n, 40)
    pts = np.concatenate((x[:, S_TIPS].reshape(n, 5, 3), x[:, None, S_PALM]), axis=1)
    d = np.linalg.norm(pts[:, _V1_A] - pts[:, _V1_B], axis=2) * 1000.0
    return np.column_stack((wp - hp, wy - hy, ed, d))


def all_defined(values: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """The thesis's 87 "all defined" values of one hand: a row ``(F,)`` and its joints ``(5, 5, 3)``."""
    pts = np.concatenate((joints[:, 4], joints[:, 3]))
    d = np.linalg.norm(pts[_AD_A] - pts[_AD_B], axis=1) / values[I_HAND_SIZE]
    return np.concatenate((values[S_ED_WRIST], values[S_ED], d))
