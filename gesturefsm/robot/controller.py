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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gesturefsm.robot.ik import IKResult, IKSolver
from gesturefsm.robot.model import JointLimits, joint_limits

STATUSES = ("idle", "moving", "reached", "unreachable", "blocked", "invalid")


@dataclass
class ControlStatus:
    status: str
    ik: IKResult | None = None
    tracking_err_rad: float = 0.0


class Controller:
    def __init__(self, sim, ik: IKSolver | None = None, limits: JointLimits | None = None,
                 reach_tol_rad: float = 2e-3, block_err_rad: float = 0.08, block_time_s: float = 0.3,
                 max_joint_jump: float = 0.3, max_tool_speed: float | None = None):
        self.sim = sim
        self.ik = ik or IKSolver()
        self.limits = limits or joint_limits()
        self.reach_tol = reach_tol_rad
        self.block_err = block_err_rad
        self.block_time = block_time_s
        self.max_joint_jump = max_joint_jump  # rad: a new goal's joints this far away is another branch
        self.max_tool_speed = max_tool_speed  # m/s, None: joint limits only
        self.resolve_m = 3e-4  # a goal that moved less than this keeps its IK solution (sensor jitter)
        self.reset()

    def reset(self) -> None:
        self.q_cmd = self.sim.q()
        self.q_goal = self.q_cmd.copy()
        self.v_cmd = np.zeros(7)   # commanded joint velocity, rad/s
        self.speed = 0.0           # its largest component
        self.status = ControlStatus("idle")
        self._blocked_for = 0.0
        self.goal_pos = self.sim.tool_pose()[0]
        self._last_goal = None
        self._last_restart = -1e9

    def set_goal(self, pos: np.ndarray, quat_xyzw: np.ndarray | None = None) -> ControlStatus:
        """Aim at a tool pose (base frame). Returns the IK outcome; the arm moves on ``tick``."""
        pos = np.asarray(pos, float)
        if pos.shape != (3,) or not np.isfinite(pos).all() or (
                quat_xyzw is not None and not np.isfinite(np.asarray(quat_xyzw, float)).all()):
            self.status = ControlStatus("invalid")
            return self.status
        quat = None if quat_xyzw is None else np.asarray(quat_xyzw, float)
        same = (self._last_goal is not None and np.abs(pos - self._last_goal[0]).max() < self.resolve_m
                and ((quat is None and self._last_goal[1] is None) or (
                    quat is not None and self._last_goal[1] is not None
                    and abs(abs(quat @ self._last_goal[1]) - 1.0) < 1e-6)))
        if same and self.status.status != "unreachable":
            return self.status  # the hand held still: no new IK
        self._last_goal = (pos.copy(), None if quat is None else quat.copy())
        # random restarts cost ~10 ms: at most a few times a second while the goal stays out of reach
        now = self.sim.time
        restarts = now - self._last_restart >= 0.25
        res = self.ik.solve(pos, quat_xyzw, seed_q=self.q_goal, restarts=restarts)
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

    def tick(self) -> ControlStatus:
        """One control period: advance the command and the simulation."""
        dt = self.sim.period
        vmax = float(self.limits.velocity.min())
        amax = float(self.limits.acceleration.min())
        delta = self.q_goal - self.q_cmd
        dist = float(np.abs(delta).max())
        if dist < 1e-9:
            v_des = np.zeros(7)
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
        self.q_cmd = np.minimum(np.maximum(self.q_cmd + step, self.limits.lower), self.limits.upper)
        self.speed = float(np.abs(self.v_cmd).max())
        self.sim.step(self.q_cmd)
        err = float(np.abs(self.sim.q() - self.q_cmd).max())
        self._blocked_for = self._blocked_for + dt if err > self.block_err else 0.0
        st = self.status.status
        if self._blocked_for >= self.block_time:
            st = "blocked"
        elif st in ("moving", "reached", "idle", "blocked"):
            left = float(np.abs(self.q_goal - self.q_cmd).max())
            st = "reached" if left < 1e-9 and err < self.reach_tol * 10 else "moving" if left >= 1e-9 else st
        self.status = ControlStatus(st, self.status.ik, err)
        return self.status
