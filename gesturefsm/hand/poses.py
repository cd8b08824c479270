"""The static poses the synthetic hand can show, by the names gesture YAML uses.

Each pose is finger parameters (see :mod:`gesturefsm.hand.handmodel`) plus a palm
orientation. Touching poses (pinch, italian) are solved per hand size so the
fingertips really meet.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from gesturefsm.hand.handmodel import HandGeometry, skeleton_local, solve_tips

OPEN = (5.0, 6.0, 3.0)
CLOSED = (75.0, 95.0, 55.0)
THUMB_OPEN = (30.0, 5.0, 5.0, 5.0)
THUMB_CLOSED = (75.0, 40.0, 45.0, 40.0)
THUMB_UP = (5.0, 0.0, 3.0, 3.0)
SPREAD = (12.0, 0.0, -10.0, -22.0)  # abduction of index..pinky in an open hand

PALM_DOWN = ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0))  # direction, normal (right hand)
PALM_SIDEWAYS = ((0.0, 0.0, -1.0), (-1.0, 0.0, 0.0))  # thumb up (right hand)


@dataclass(frozen=True)
class Pose:
    """A static pose: its name, finger parameters (5, 4) in degrees, and the palm direction and
    normal of a right hand (sensor frame)."""

    name: str
    params: np.ndarray  # (5, 4) degrees
    direction: tuple  # palm direction and normal for a right hand, sensor frame
    normal: tuple

    def settle(self, params: np.ndarray, geom: HandGeometry) -> np.ndarray:
        """Make jittered ``params`` still show this pose: touching fingertips touch again.

        A person holding a pinch with slightly different joint angles still closes
        the gap; without this, pose jitter would open every touching pose.
        """
        if self.name == "pinch":
            target = skeleton_local(params, geom)[1, 4]
            return solve_tips(params, geom, [0], target, {0: [0, 1, 2, 3]})
        if self.name == "italian":
            return solve_tips(params, geom, [0, 1, 2, 3, 4], _ITALIAN_TIP * geom.scale, _ITALIAN_FREE)
        groups = {"spock": ([1, 2], [3, 4]), "respectful": ([1, 2, 3],)}.get(self.name)
        if groups:  # fingers pressed together keep their spread and bend as one
            params = params.copy()
            params[1:, 0] = self.params[1:, 0]
            for g in groups:
                params[g, 1:] = params[g, 1:].mean(axis=0)
        return params


_ITALIAN_TIP = np.array([0.085, 0.0, 0.055])
_ITALIAN_FREE = {0: [0, 1, 2, 3], 1: [0, 1, 2], 2: [0, 1, 2], 3: [0, 1, 2], 4: [0, 1, 2]}


def _fingers(thumb, states, abd=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    p = np.zeros((5, 4))
    p[0] = thumb
    for i, (st, a) in enumerate(zip(states, abd)):
        p[i + 1, 0] = a
        p[i + 1, 1:] = st
    return p


def _base(name: str, geom: HandGeometry) -> Pose:
    O, C = OPEN, CLOSED
    down, side = PALM_DOWN, PALM_SIDEWAYS
    sp = SPREAD
    table = {
        "open_hand": (_fingers(THUMB_OPEN, (O, O, O, O), sp), down),
        "five": (_fingers(THUMB_OPEN, (O, O, O, O), sp), down),
        "grab": (_fingers(THUMB_CLOSED, (C, C, C, C)), down),
        "point": (_fingers(THUMB_CLOSED, (O, C, C, C), (4, 0, 0, 0)), down),
        "one": (_fingers(THUMB_CLOSED, (O, C, C, C), (4, 0, 0, 0)), down),
        "victory": (_fingers(THUMB_CLOSED, (O, O, C, C), (12, -10, 0, 0)), down),
        "two": (_fingers(THUMB_CLOSED, (O, O, C, C), (12, -10, 0, 0)), down),
        "three": (_fingers(THUMB_OPEN, (O, O, C, C), (10, -6, 0, 0)), down),
        "four": (_fingers(THUMB_CLOSED, (O, O, O, O), sp), down),
        "rock": (_fingers(THUMB_CLOSED, (O, C, C, O), (6, 0, 0, -16)), down),
        "respectful": (_fingers(THUMB_CLOSED, (O, O, O, C), (-4, 0, 4, 0)), down),
        "spock": (_fingers(THUMB_OPEN, (O, O, O, O), (0, 12, -12, 4)), down),
        "thumbs_up": (_fingers(THUMB_UP, (C, C, C, C)), side),
    }
    if name == "pinch":  # OK sign: thumb and index tips meet, the other three open
        p = _fingers(THUMB_OPEN, ((35, 45, 25), O, O, O), (0, 0, -8, -16))
        target = skeleton_local(p, geom)[1, 4]
        p = solve_tips(p, geom, [0], target, {0: [0, 1, 2, 3]})
        return Pose(name, p, *down)
    if name == "italian":  # all five tips bunched at one point in front of the palm
        p = _fingers((60, 40, 20, 20), ((50, 30, 10),) * 4)
        p = solve_tips(p, geom, [0, 1, 2, 3, 4], _ITALIAN_TIP * geom.scale, _ITALIAN_FREE)
        return Pose(name, p, (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    if name not in table:
        raise KeyError(name)
    params, (d, n) = table[name]
    return Pose(name, params.astype(float), d, n)


POSE_NAMES = (
    "open_hand",
    "grab",
    "pinch",
    "point",
    "respectful",
    "spock",
    "rock",
    "victory",
    "italian",
    "thumbs_up",
    "one",
    "two",
    "three",
    "four",
    "five",
)


@lru_cache(maxsize=512)
def pose(name: str, scale: float = 1.0) -> Pose:
    """The pose ``name`` for a hand of size ``scale`` (cached: touching poses are solved)."""
    return _base(name, HandGeometry(round(scale, 4)))
