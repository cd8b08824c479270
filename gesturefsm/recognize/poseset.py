"""The feature vector learned static recognizers see: a hand pose, not a hand position.

Open/close per finger, fingertip distances over hand size, the bone-chain angle
differences (wrapped), palm normal and direction (palm up and palm down are
different poses in mmhgr), and each fingertip's distance from the palm over hand
size. Nothing that needs the wrist or the carp joints (mmhgr has neither), and
no position or velocity (a pose is a pose anywhere over the sensor).
"""

from __future__ import annotations

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX, FEATURE_NAMES, I_HAND_SIZE, S_PALM, S_TIPS

_PICK = ([n for n in FEATURE_NAMES if n.startswith("oc.")]
         + [n for n in FEATURE_NAMES if n.startswith("distn.")]
         + [n for n in FEATURE_NAMES if n.startswith("ed.") and not n.startswith("ed.wrist")]
         + ["normal.x", "normal.y", "normal.z", "direction.x", "direction.y", "direction.z"])
_IDX = np.array([FEATURE_INDEX[n] for n in _PICK])
POSE_FEATURES: tuple[str, ...] = tuple(_PICK) + tuple(f"tip_palm_n.{f}" for f in
                                                      ("thumb", "index", "middle", "ring", "pinky"))
FEATURE_SET = "pose_v1"


def pose_features(values: np.ndarray) -> np.ndarray:
    """Processed-frame rows ``(N, F)`` (or one row) -> pose features ``(N, len(POSE_FEATURES))``."""
    x = np.atleast_2d(values)
    tips = x[:, S_TIPS].reshape(len(x), 5, 3)
    palm = x[:, S_PALM][:, None]
    tip_palm = np.linalg.norm(tips - palm, axis=2) / x[:, I_HAND_SIZE, None]
    return np.column_stack((x[:, _IDX], tip_palm))
