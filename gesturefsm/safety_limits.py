"""The safety limits, defined once: each default with the bounds a file may set it within.

A behaviour's ``settings:`` and a robot configuration read their limits through
:func:`read_limit`, so ``gesturefsm check`` refuses the same absurd value (a tool
speed of 1e9 m/s, a hand that may be lost for a day) in either file at its line,
and a limit's default lives here alone. The bounds are what a collaborative arm
can be asked for, not what the simulation survives: 1 m/s is four times the
default tool speed and still an arm a person can step away from; pi rad/s per
joint is above every iiwa joint's rated speed, so the robot's own limit stays the
last word.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gesturefsm.yamlio import Doc


@dataclass(frozen=True)
class Limit:
    """One safety limit: its default and the closed range a file may set it within."""

    default: float
    lo: float
    hi: float
    unit: str
    meaning: str


TOOL_SPEED = Limit(0.25, 0.001, 1.0, "m/s", "the commanded tool tip's speed")
JOINT_SPEED = Limit(1.5, 0.01, math.pi, "rad/s", "every commanded joint's speed")
HAND_STALE = Limit(0.1, 0.01, 1.0, "s", "no fresh hand frame this long: hold the arm")
STATE_STALE = Limit(0.2, 0.01, 5.0, "s", "no trusted joint state this long: stop commanding")
STATE_TRUST = Limit(0.3, 0.05, 5.0, "s", "joint states believed once plausible this long without a break")
HOLD = Limit(0.1, 0.0, 2.0, "s", "after stopping, repeat the last command this long")
DEBOUNCE = Limit(0.1, 0.0, 2.0, "s", "a static gesture counts once it has lasted this long")
RELEASE = Limit(0.6, 0.0, 5.0, "s", "a static gesture ends once it has been gone this long")
MIN_CONFIDENCE = Limit(0.0, 0.0, 1.0, "", "recognitions under this confidence fire nothing")
# A joint state further than this outside the joint limits, or moving faster than the joint
# speed limit by more than this factor, is not the arm: a margin for encoder noise and a
# controller overshooting, never for a jump (measured by bench/attack.py, docs/safety.md)
STATE_LIMIT_MARGIN_RAD = 0.02
STATE_SPEED_FACTOR = 2.0

# a behaviour's settings: key -> limit
BEHAVIOUR = {
    "debounce_s": DEBOUNCE,
    "release_s": RELEASE,
    "stale_s": HAND_STALE,
    "max_speed": TOOL_SPEED,
    "min_confidence": MIN_CONFIDENCE,
}
# a ROS 2 robot configuration: key -> limit
ROBOT = {
    "stale_s": STATE_STALE,
    "trust_s": STATE_TRUST,
    "hold_s": HOLD,
    "max_joint_speed": JOINT_SPEED,
    "max_tool_speed": TOOL_SPEED,
}


def read_limit(d: Doc, key: str, limit: Limit) -> float:
    """The value of ``key`` in ``d`` within ``limit``'s bounds (its default when absent); a
    value outside them is a :class:`ConfigError` at its line."""
    return d.number(key, limit.default, min=limit.lo, max=limit.hi)


def read_limits(d: Doc, limits: dict[str, Limit]) -> dict[str, float]:
    """Every limit of ``limits`` read from ``d`` (see :func:`read_limit`)."""
    return {k: read_limit(d, k, lim) for k, lim in limits.items()}
