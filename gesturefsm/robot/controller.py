"""The 100 Hz controller: a target tool pose in, joint targets out.

Each goal is solved by IK warm-started from the last commanded joints. The
command then moves along the straight joint-space line to the solution (thesis
eq. 3.2 interpolates j0 -> jg linearly), at most ``velocity`` rad/s per joint,
changing speed by at most ``acceleration`` rad/s^2, and braking in time to stop
at the goal. A goal IK cannot reach is never jumped to: the arm holds and the
status says ``unreachable``; so is one whose only solution lies on another branch of
the IK (some joint further than ``max_joint_jump`` plus 5 rad per metre and 2 rad
per radian of the goal's change), which the straight joint line would reach by
swinging the arm. A NaN goal is refused (``invalid``) and
nothing moves.

Two limits have the last word on every commanded step, after IK, joint limits and
acceleration (:meth:`Controller._last_word`): the tool tip moves at most
``max_tool_speed`` per second, and never further out of the active ``workspace`` box
than it already is (inside stays inside; after a switch to another box the distance
only shrinks). Goals are clamped to that box. They can only shorten or bend a step,
so a step that cannot be made safe is not made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gesturefsm.robot.arm import Arm
from gesturefsm.robot.ik import IKResult, IKSolver
from gesturefsm.robot.model import JointLimits

BOX_TOL_M = 1e-3  # "inside the box": to the IK's accuracy
TRANSIT_SLACK_M = 0.01  # on the way into a new box, how far a step may stray from the closest approach

STATUSES = ("idle", "moving", "reached", "unreachable", "blocked", "invalid")


def _out_of(p: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> float:
    """How far (Chebyshev, m) ``p`` lies outside ``box`` (lo, hi); 0 inside."""
    return float(np.max(np.maximum(np.maximum(box[0] - p, p - box[1]), 0.0)))


@dataclass
class ControlStatus:
    """The controller's state after a goal or a tick: ``status`` (idle, moving, unreachable,
    invalid, ...), the IK outcome behind it and the joint tracking error (rad)."""

    status: str
    ik: IKResult | None = None
    tracking_err_rad: float = 0.0


class Controller:
    """Turns tool pose goals into joint targets each control period, within the joint limits."""

    def __init__(
        self,
        arm: Arm,
        ik: IKSolver | None = None,
        limits: JointLimits | None = None,
        reach_tol_rad: float = 2e-3,
        block_err_rad: float = 0.08,
        block_time_s: float = 0.3,
        max_joint_jump: float = 0.3,
        max_tool_speed: float | None = None,
    ):
        self.arm = arm
        self.ik = ik or IKSolver(arm.model)
        self.limits = limits or self.ik.limits
        self.reach_tol = reach_tol_rad
        self.block_err = block_err_rad
        self.block_time = block_time_s
        self.max_joint_jump = max_joint_jump  # rad: a new goal's joints this far away is another branch
        self.max_tool_speed = max_tool_speed  # m/s, None: joint limits only
        self.resolve_m = 3e-4  # a goal that moved less than this keeps its IK solution (sensor jitter)
        self.workspace = None  # the active Workspace (box_start, box_size) of the mapping; None: no box
        self.reset()

    def reset(self) -> None:
        """Forget goals and motion: command and goal are the measured joints, the status idle."""
        self.q_cmd = self.arm.q()
        self.q_goal = self.q_cmd.copy()
        self.v_cmd = np.zeros(len(self.q_cmd))  # commanded joint velocity, rad/s
        self.speed = 0.0  # its largest component
        self.status = ControlStatus("idle")
        self._blocked_for = 0.0
        self.goal_pos = self.arm.tool_pose()[0]
        self._last_goal = None
        self._last_restart = -1e9
        self._p_cmd = self.ik.fk(self.q_cmd)[:3, 3].copy()  # tool tip of the commanded joints
        self._box_key = None  # the box the envelope below belongs to
        self._envelope = 0.0  # m: how far outside the box the commanded tool may be

    def set_goal(self, pos: np.ndarray, quat_xyzw: np.ndarray | None = None) -> ControlStatus:
        """Aim at a tool pose (base frame). Returns the IK outcome; the arm moves on ``tick``."""
        pos = np.asarray(pos, float)
        if (
            pos.shape != (3,)
            or not np.isfinite(pos).all()
            or (quat_xyzw is not None and not np.isfinite(np.asarray(quat_xyzw, float)).all())
        ):
            self.status = ControlStatus("invalid")
            return self.status
        quat = None if quat_xyzw is None else np.asarray(quat_xyzw, float)
        box = self._box()
        if box is not None:
            pos = np.minimum(np.maximum(pos, box[0]), box[1])  # never aim outside the workspace
        same = (
            self._last_goal is not None
            and np.abs(pos - self._last_goal[0]).max() < self.resolve_m
            and (
                (quat is None and self._last_goal[1] is None)
                or (
                    quat is not None
                    and self._last_goal[1] is not None
                    and abs(abs(quat @ self._last_goal[1]) - 1.0) < 1e-6
                )
            )
        )
        if same and self.status.status != "unreachable":
            return self.status  # the hand held still: no new IK
        self._last_goal = (pos.copy(), None if quat is None else quat.copy())
        # random restarts cost ~10 ms: at most a few times a second while the goal stays out of reach
        now = self.arm.time
        restarts = now - self._last_restart >= 0.25
        res = self.ik.solve(pos, quat_xyzw, seed_q=self.q_goal, restarts=None if restarts else 0)
        if restarts and not res.converged:
            self._last_restart = now
        jump = np.abs(res.q - self.q_goal).max() if res.converged else 0.0
        if res.converged and jump > self.max_joint_jump and jump > self._jump_allowance(pos, quat):
            # another branch of the IK: reaching it would swing the arm through the workspace.
            # Hold instead, and say so.
            self.status = ControlStatus("unreachable", res)
        elif res.converged:
            self.q_goal = res.q
            self.goal_pos = pos
            self.status = ControlStatus("moving", res)
        else:
            self.status = ControlStatus("unreachable", res)  # keep the previous goal: no jump
        return self.status

    def _jump_allowance(self, pos: np.ndarray, quat: np.ndarray | None) -> float:
        """How far the joints may move for this goal change: far goals and turns need more."""
        from gesturefsm.robot.ik import quat_xyzw_to_matrix, rotation_error

        T = self.ik.fk(self.q_goal)
        turn = 0.0
        if quat is not None:
            turn = float(np.linalg.norm(rotation_error(quat_xyzw_to_matrix(quat), T[None, :3, :3])[0]))
        return self.max_joint_jump + 5.0 * float(np.linalg.norm(pos - T[:3, 3])) + 2.0 * turn

    def hold(self) -> np.ndarray:
        """Stop where the command can (decelerating within the limits); returns that tool position."""
        q = self.q_cmd
        v = self.speed
        a = float(self.limits.acceleration.min())
        direction = self.q_goal - q
        n = np.abs(direction).max()
        if n > 1e-9 and v > 0:
            stop = v * v / (2 * a)
            self.q_goal = q + direction / n * min(stop, n)
        else:
            self.q_goal = q.copy()
        self._last_goal = None
        return self.ik.fk(self.q_goal)[:3, 3].copy()

    def _box(self) -> tuple[np.ndarray, np.ndarray] | None:
        ws = self.workspace
        if ws is None:
            return None
        lo = np.asarray(ws.box_start, float)
        return lo, lo + np.asarray(ws.box_size, float)

    def _last_word(self, q_new: np.ndarray) -> np.ndarray:
        """``q_new``, or a shorter (or slid) step that keeps the tool-speed cap and the box.

        Inside the box (to IK accuracy, ``BOX_TOL_M``) the tool stays inside. Outside it
        (a new box after a switch) it may not go further out than ``TRANSIT_SLACK_M``
        beyond the closest it has come, so it heads in without a joint line having to be
        straight in space. A step that would cross that envelope is slid back onto it by
        one resolved-rate correction (the arm glides along the wall instead of sticking
        to it); then the step is shortened until both limits hold, or not made at all.
        """
        box = self._box()
        cap = None if self.max_tool_speed is None else self.max_tool_speed * self.arm.period
        if box is None and cap is None:
            return q_new
        p0 = self._p_cmd
        p = self.ik.fk(q_new)[:3, 3]
        if box is not None:
            key = (box[0].tobytes(), box[1].tobytes())
            if key != self._box_key:  # a new box: start from where the tool is
                o = _out_of(p0, box)
                self._box_key, self._envelope = key, BOX_TOL_M if o <= BOX_TOL_M else o + TRANSIT_SLACK_M
            r = self._envelope
            lo, hi = box[0] - r, box[1] + r
            if (p < lo).any() or (p > hi).any():
                J, _ = self.ik.jacobian(q_new)
                dq = np.linalg.lstsq(J[0, :3], np.minimum(np.maximum(p, lo), hi) - p, rcond=None)[0]
                q_new = np.minimum(np.maximum(q_new + dq, self.limits.lower), self.limits.upper)
                p = self.ik.fk(q_new)[:3, 3]
        q0 = self.q_cmd
        for _ in range(8):
            d = float(np.linalg.norm(p - p0))
            fast = cap is not None and d > cap
            out = box is not None and ((p < lo).any() or (p > hi).any())
            if not fast and not out:
                self._p_cmd = p.copy()
                if box is not None:
                    o = _out_of(p, box)
                    self._envelope = BOX_TOL_M if o <= BOX_TOL_M else min(self._envelope, o + TRANSIT_SLACK_M)
                return q_new
            s = 0.98 * cap / d if fast else 0.5
            q_new = q0 + s * (q_new - q0)
            p = self.ik.fk(q_new)[:3, 3]
        return q0.copy()  # nothing safe found: stand still this tick

    def tick(self) -> ControlStatus:
        """One control period: advance the command and the arm."""
        dt = self.arm.period
        vmax = float(self.limits.velocity.min())
        amax = float(self.limits.acceleration.min())
        delta = self.q_goal - self.q_cmd
        dist = float(np.abs(delta).max())
        if dist < 1e-9:
            v_des = np.zeros(len(delta))
        else:
            # along the straight line to the goal, at the speed from which we can still stop there
            v_des = delta / dist * min(vmax, math.sqrt(2 * amax * dist), dist / dt)
        # (no joint is further than ~1.2 m from the tool: below that bound no check is needed)
        if self.max_tool_speed is not None and dist >= 1e-9 and 1.2 * np.abs(v_des).sum() > self.max_tool_speed:
            # and the tool tip no faster than max_tool_speed: a joint-space line can swing it
            J, _ = self.ik.jacobian(self.q_cmd)
            lin = J[0, :3] @ v_des
            v_tool = math.sqrt(lin @ lin)
            if v_tool > self.max_tool_speed:
                v_des = v_des * (self.max_tool_speed / v_tool)
        # every joint's velocity changes by at most amax * dt: a new goal bends the path smoothly
        self.v_cmd = self.v_cmd + np.minimum(np.maximum(v_des - self.v_cmd, -amax * dt), amax * dt)
        step = self.v_cmd * dt
        if dist < 1e-9 or np.abs(step).max() >= dist and np.array_equal(np.sign(step), np.sign(delta)):
            if np.abs(self.v_cmd).max() <= amax * dt + 1e-12:
                step = delta  # arrive: the last, small step lands on the goal
        q_new = np.minimum(np.maximum(self.q_cmd + step, self.limits.lower), self.limits.upper)
        q_safe = self._last_word(q_new)
        if q_safe is not q_new:
            self.v_cmd = (q_safe - self.q_cmd) / dt  # what was really commanded: brake from there
        self.q_cmd = q_safe
        self.speed = float(np.abs(self.v_cmd).max())
        self.arm.step(self.q_cmd)
        err = float(np.abs(self.arm.q() - self.q_cmd).max())
        self._blocked_for = self._blocked_for + dt if err > self.block_err else 0.0
        st = self.status.status
        if self._blocked_for >= self.block_time:
            st = "blocked"
        elif st in ("moving", "reached", "idle", "blocked"):
            left = float(np.abs(self.q_goal - self.q_cmd).max())
            st = "reached" if left < 1e-9 and err < self.reach_tol * 10 else "moving" if left >= 1e-9 else st
        self.status = ControlStatus(st, self.status.ik, err)
        return self.status
