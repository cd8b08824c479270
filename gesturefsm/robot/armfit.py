"""What is derived from an arm's kinematics: its reach, its home joints, and how much a scene laid
out for the default arm is scaled to fit it.

Reach is measured, not declared: the furthest the tool tip gets from the base's vertical axis
while at or above the table, over 4096 seeded random joint configurations within the limits.
The shipped scenes are laid out for the iiwa; for another arm every length in a scene (positions,
sizes, zones, travel, the workspace boxes, the hand's mapping scale) is multiplied by the ratio
of its reach to the iiwa's, measured the same way, unless the arm file says ``scene_scale:`` or
the scene says ``fit: none`` (a scene laid out for one's own arm). docs/design.md says why a
scale rather than a variant of each scene for each arm.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from gesturefsm.robot.model import ArmModel

if TYPE_CHECKING:  # armfit stands above ik: only the annotation names it here
    from gesturefsm.robot.ik import IKSolver

REACH_SAMPLES = 4096


def arm_reach(arm: ArmModel) -> float:
    """The arm's reach over the table (m): see the module docstring."""
    return _reach(arm.kinematic_text, tuple(arm.limits.lower), tuple(arm.limits.upper))


@lru_cache(maxsize=16)
def _reach(kinematic_text: str, lower: tuple, upper: tuple) -> float:
    from gesturefsm.robot.ik import _chain

    _, kin = _chain(kinematic_text)
    q = np.random.default_rng(0).uniform(lower, upper, (REACH_SAMPLES, len(lower)))
    p = kin.fk_all(q)[0][:, :3, 3]
    over = p[:, 2] >= 0.0
    if not over.any():
        return 0.0
    return float(np.round(np.hypot(p[over, 0], p[over, 1]).max(), 3))


def scene_scale(arm: ArmModel | None) -> float:
    """The factor scenes are scaled by for ``arm``: its arm file's ``scene_scale``, else its reach
    over the default arm's (1 for the default arm and for None)."""
    if arm is None:
        return 1.0
    if arm.scene_scale is not None:
        return float(arm.scene_scale)
    from gesturefsm.robot.armfile import default_arm

    ref = default_arm()
    if arm.kinematic_text == ref.kinematic_text:
        return 1.0
    return round(arm_reach(arm) / arm_reach(ref), 3)


_HOMES: dict[str, np.ndarray] = {}  # by the arm's URDF text: the IK behind a derived home runs once


def arm_home(arm: ArmModel) -> np.ndarray:
    """The arm's home joints: its arm file's ``home``, else the joints that put the tool tip
    pointing down above the table in front of the base (half the reach out, a quarter up)."""
    if arm.home is not None:
        return arm.home.copy()
    if arm.kinematic_text not in _HOMES:
        from gesturefsm.robot.ik import IKSolver

        mid = (arm.limits.lower + arm.limits.upper) / 2
        r = arm_reach(arm)
        goal = np.array([0.5 * r, 0.0, 0.25 * r])
        solver = IKSolver(arm, restarts=64)
        res = solver.solve(goal, np.array([1.0, 0, 0, 0]), seed_q=mid)
        if not res.converged:
            res = solver.solve(goal, None, seed_q=mid)
        _HOMES[arm.kinematic_text] = res.q if res.converged else mid
    return _HOMES[arm.kinematic_text].copy()


def home_joints(scene, solver: IKSolver | None = None) -> np.ndarray:
    """Joints that put the tool at ``scene``'s ``home`` pose (if it has one), oriented as its
    workspace wants it, so the first goal needs no large turn; else the arm's home joints."""
    from gesturefsm.robot.ik import IKSolver

    solver = solver or IKSolver()
    start = arm_home(solver.arm)
    home = scene.poses.get("home")
    if home is None:
        return start
    r = solver.solve(home, scene.mapping.active.orientation, seed_q=start)
    return r.q if r.converged else start
