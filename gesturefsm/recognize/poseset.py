"""The feature vector learned static recognizers see: a hand pose, not a hand position.

Open/close per finger, fingertip distances over hand size, the bone-chain angle
differences (wrapped), palm normal and direction (palm up and palm down are
different poses in mmhgr), and each fingertip's distance from the palm over hand
size, and (``pose_v2``) the direction of each proximal, intermediate and distal
bone in the hand's own axes (x across the palm, y out of its back, z from the
fingers to the wrist), which lifted held-out mmhgr users from 88.8% to 90.3%
(bench/static_models.py). Nothing that needs the wrist or the carp joints (mmhgr
has neither), and no position or velocity (a pose is a pose anywhere over the sensor).
"""

from __future__ import annotations

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX, FEATURE_NAMES, I_HAND_SIZE, S_PALM, S_TIPS
from gesturefsm.hand.frame import BONES, FINGERS

_PICK = ([n for n in FEATURE_NAMES if n.startswith("oc.")]
         + [n for n in FEATURE_NAMES if n.startswith("distn.")]
         + [n for n in FEATURE_NAMES if n.startswith("ed.") and not n.startswith("ed.wrist")]
         + ["normal.x", "normal.y", "normal.z", "direction.x", "direction.y", "direction.z"])
_IDX = np.array([FEATURE_INDEX[n] for n in _PICK])
_BONES = [(f, b) for f in FINGERS for b in BONES[1:]]          # no metacarpal: it needs the carp joint
_DIR_IDX = np.array([[FEATURE_INDEX[f"dir.{f}.{b}.{a}"] for a in "xyz"] for f, b in _BONES])
_N_IDX = np.array([FEATURE_INDEX[f"normal.{a}"] for a in "xyz"])
_D_IDX = np.array([FEATURE_INDEX[f"direction.{a}"] for a in "xyz"])
POSE_FEATURES: tuple[str, ...] = (tuple(_PICK) + tuple(f"tip_palm_n.{f}" for f in FINGERS)
                                  + tuple(f"hand_dir.{f}.{b}.{a}" for f, b in _BONES for a in "xyz"))
FEATURE_SET = "pose_v2"


def pose_features(values: np.ndarray) -> np.ndarray:
    """Processed-frame rows ``(N, F)`` (or one row) -> pose features ``(N, len(POSE_FEATURES))``."""
    x = np.atleast_2d(values)
    tips = x[:, S_TIPS].reshape(len(x), 5, 3)
    palm = x[:, S_PALM][:, None]
    tip_palm = np.linalg.norm(tips - palm, axis=2) / x[:, I_HAND_SIZE, None]
    y_ax, z_ax = -x[:, _N_IDX], -x[:, _D_IDX]
    axes = np.stack([np.cross(y_ax, z_ax), y_ax, z_ax], 1)             # (N, 3, 3): rows are the hand's axes
    bones = x[:, _DIR_IDX.ravel()].reshape(len(x), len(_BONES), 3)
    in_hand = np.einsum("nij,nbj->nbi", axes, bones).reshape(len(x), -1)
    return np.column_stack((x[:, _IDX], tip_palm, in_hand))
