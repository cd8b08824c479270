"""The feature vectors learned static recognizers see: a hand pose, not a hand position.

``pose_v1`` (66): open/close per finger, fingertip distances over hand size, the
bone-chain angle differences (wrapped), palm normal and direction (palm up and
palm down are different poses in mmhgr), and each fingertip's distance from the
palm over hand size. ``pose_v2`` (111) adds the direction of each proximal,
intermediate and distal bone in the hand's own axes (x across the palm, y out of
its back, z from the fingers to the wrist). ``pose_hand`` (80) keeps only what does
not depend on which way the palm faces: open/close, fingertip distances and
fingertip-palm distances over hand size, the bone directions and the fingertips
(about the palm, over hand size) in the hand's own axes. mmhgr recorded its fists
palm sideways; a task holds them palm down: a model that learned the palm's
orientation as part of the pose reads them as nothing.

Measured on held-out mmhgr users (bench/static_models.py): v2 lifts the GP's
accuracy on 16 poses by 1.5 points on every fold, but a pose it never saw then
looks familiar more often (AUROC of rejection 0.85 against 0.915), so the default
stays v1: not moving on an unknown pose matters more. A model's card names its set.
Nothing here needs the wrist or the carp joints (mmhgr has neither), and nothing
is a position or velocity (a pose is a pose anywhere over the sensor).
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX, FEATURE_NAMES, I_HAND_SIZE, S_PALM, S_TIPS
from gesturefsm.hand.frame import BONES, FINGERS
from gesturefsm.registry import Registry

_PICK = (
    [n for n in FEATURE_NAMES if n.startswith("oc.")]
    + [n for n in FEATURE_NAMES if n.startswith("distn.")]
    + [n for n in FEATURE_NAMES if n.startswith("ed.") and not n.startswith("ed.wrist")]
    + ["normal.x", "normal.y", "normal.z", "direction.x", "direction.y", "direction.z"]
)
_IDX = np.array([FEATURE_INDEX[n] for n in _PICK])
_BONES = [(f, b) for f in FINGERS for b in BONES[1:]]  # no metacarpal: it needs the carp joint
_DIR_IDX = np.array([[FEATURE_INDEX[f"dir.{f}.{b}.{a}"] for a in "xyz"] for f, b in _BONES])
_N_IDX = np.array([FEATURE_INDEX[f"normal.{a}"] for a in "xyz"])
_D_IDX = np.array([FEATURE_INDEX[f"direction.{a}"] for a in "xyz"])


@dataclass(frozen=True)
class PoseSet:
    """A named pose feature set: its feature names and the function computing them from rows."""

    name: str
    names: tuple[str, ...]
    fn: Callable[[np.ndarray], np.ndarray]


POSE_SETS: Registry[PoseSet] = Registry("pose feature set")


def _v1(x: np.ndarray) -> np.ndarray:
    tips = x[:, S_TIPS].reshape(len(x), 5, 3)
    palm = x[:, S_PALM][:, None]
    tip_palm = np.linalg.norm(tips - palm, axis=2) / x[:, I_HAND_SIZE, None]
    return np.column_stack((x[:, _IDX], tip_palm))


def _v2(x: np.ndarray) -> np.ndarray:
    y_ax, z_ax = -x[:, _N_IDX], -x[:, _D_IDX]
    axes = np.stack([np.cross(y_ax, z_ax), y_ax, z_ax], 1)  # (N, 3, 3): rows are the hand's axes
    bones = x[:, _DIR_IDX.ravel()].reshape(len(x), len(_BONES), 3)
    in_hand = np.einsum("nij,nbj->nbi", axes, bones).reshape(len(x), -1)
    return np.column_stack((_v1(x), in_hand))


_SHAPE_IDX = np.array([FEATURE_INDEX[n] for n in _PICK if n.startswith(("oc.", "distn."))])


def _hand(x: np.ndarray) -> np.ndarray:
    """Nothing in the sensor's axes: the fingers as the hand itself holds them, whichever way its palm faces."""
    n = len(x)
    y_ax, z_ax = -x[:, _N_IDX], -x[:, _D_IDX]
    axes = np.stack([np.cross(y_ax, z_ax), y_ax, z_ax], 1)
    bones = x[:, _DIR_IDX.ravel()].reshape(n, len(_BONES), 3)
    in_hand = np.einsum("nij,nbj->nbi", axes, bones).reshape(n, -1)
    tips = (x[:, S_TIPS].reshape(n, 5, 3) - x[:, S_PALM][:, None]) / x[:, I_HAND_SIZE, None, None]
    tips_in_hand = np.einsum("nij,nbj->nbi", axes, tips)
    return np.column_stack((x[:, _SHAPE_IDX], np.linalg.norm(tips, axis=2), in_hand, tips_in_hand.reshape(n, -1)))


_V1_NAMES = tuple(_PICK) + tuple(f"tip_palm_n.{f}" for f in FINGERS)
POSE_SETS.register("pose_v1", PoseSet("pose_v1", _V1_NAMES, _v1))
POSE_SETS.register(
    "pose_v2", PoseSet("pose_v2", _V1_NAMES + tuple(f"hand_dir.{f}.{b}.{a}" for f, b in _BONES for a in "xyz"), _v2)
)
POSE_SETS.register(
    "pose_hand",
    PoseSet(
        "pose_hand",
        tuple(n for n in _PICK if n.startswith(("oc.", "distn.")))
        + tuple(f"tip_palm_n.{f}" for f in FINGERS)
        + tuple(f"hand_dir.{f}.{b}.{a}" for f, b in _BONES for a in "xyz")
        + tuple(f"hand_tip_n.{f}.{a}" for f in FINGERS for a in "xyz"),
        _hand,
    ),
)
FEATURE_SET = "pose_v1"  # the default
POSE_FEATURES: tuple[str, ...] = POSE_SETS.get(FEATURE_SET).names


def pose_features(values: np.ndarray, feature_set: str = FEATURE_SET) -> np.ndarray:
    """Processed-frame rows ``(N, F)`` (or one row) -> pose features ``(N, len(names))``."""
    return POSE_SETS.get(feature_set).fn(np.atleast_2d(values))
