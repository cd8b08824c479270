"""Inverse kinematics of any arm's tool tip on pytorch-kinematics Jacobians.

Damped least squares (Levenberg-Marquardt) from a warm start (the current
joints); only when that fails, a batch of random seeds is solved at once. Joint
limits are kept by clamping every step. A chain of fewer than six joints (the
SO-101's five) cannot meet every orientation: its task is weighted, position first
and then as much of the orientation as the joints left over allow (the orientation
step is projected into the null space of the position task), and a solve has
converged once the position is met and the orientation error stops shrinking. Every result carries the errors and the
manipulability sqrt(det(J J^T)) (Yoshikawa): near zero means near a singularity.
An unreachable goal returns the closest pose found with ``converged=False``; the
caller decides what to do (the controller holds or moves towards it smoothly).
"""

from __future__ import annotations

import math
import time
from functools import lru_cache, partial
from dataclasses import dataclass

import numpy as np
import torch

from gesturefsm.robot.armfile import default_arm
from gesturefsm.robot.model import MOUNT_LINK, TOOL_LINK, ArmModel

POS_TOL = 1e-4  # m
ROT_TOL = 1e-3  # rad


@dataclass
class _Seeds:
    """Where damped least squares left a batch of seeds: joints, and the errors at those joints."""

    q: np.ndarray  # (B, dof)
    iterations: int
    ok: np.ndarray  # (B,) converged
    pos_err: np.ndarray  # (B,) m
    rot_err: np.ndarray  # (B,) rad
    J: np.ndarray  # (B, 6, dof) at q

    def take(self, k: int) -> "_Seeds":
        return _Seeds(
            self.q[k : k + 1],
            self.iterations,
            self.ok[k : k + 1],
            self.pos_err[k : k + 1],
            self.rot_err[k : k + 1],
            self.J[k : k + 1],
        )


@dataclass
class IKResult:
    """One solve: the joints, whether they meet the tolerances, and the errors *at those joints*
    (for a chain of fewer than six joints ``rot_err_rad`` is where the tool points: its turn
    about its own axis is left free)."""

    q: np.ndarray
    converged: bool
    pos_err_m: float
    rot_err_rad: float
    manipulability: float
    iterations: int
    ms: float
    restarts: int = 0

    def as_dict(self) -> dict:
        """The result as JSON-ready values (``q`` in rad rounded to 6 places, errors in m and rad, ``ms``)."""
        return {
            "q": [round(float(v), 6) for v in self.q],
            "converged": self.converged,
            "pos_err_m": self.pos_err_m,
            "rot_err_rad": self.rot_err_rad,
            "manipulability": self.manipulability,
            "iterations": self.iterations,
            "restarts": self.restarts,
            "ms": round(self.ms, 3),
        }


def quat_xyzw_to_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix (3, 3) of a quaternion (xyzw; normalised first)."""
    q = np.asarray(q, float)
    x, y, z, w = q / math.sqrt(q @ q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat_xyzw(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (xyzw) of a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat()


def rotation_error(R_goal: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vectors (base frame) that rotate ``R`` (B, 3, 3) onto ``R_goal`` (3, 3) -> (B, 3)."""
    if len(R) == 1:
        return _rotation_error_one(R_goal @ R[0].T)[None]
    E = R_goal @ R.transpose(0, 2, 1)
    v = np.stack((E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]), axis=1)
    s = 0.5 * np.linalg.norm(v, axis=1)  # sin(angle)
    c = 0.5 * (np.trace(E, axis1=1, axis2=2) - 1.0)  # cos(angle)
    ang = np.arctan2(s, c)
    out = v * np.where(s > 1e-9, ang / np.maximum(2 * s, 1e-12), 0.5)[:, None]
    near_pi = ang > np.pi - 1e-3  # v vanishes at 180 degrees: take the axis from the diagonal
    for b in np.flatnonzero(near_pi):
        from scipy.spatial.transform import Rotation

        out[b] = Rotation.from_matrix(E[b]).as_rotvec()
    return out


def _rotation_error_one(E: np.ndarray) -> np.ndarray:
    """The axis-angle vector of one rotation matrix, in plain floats (the IK's hot path)."""
    (a, b, c), (d, e, f), (g, h, i) = E.tolist()
    vx, vy, vz = h - f, c - g, d - b
    s = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)
    cos = 0.5 * (a + e + i - 1.0)
    ang = math.atan2(s, cos)
    if ang > math.pi - 1e-3:
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(E).as_rotvec()
    k = ang / (2 * s) if s > 1e-9 else 0.5
    return np.array((vx * k, vy * k, vz * k))


def _damping(pos_err):
    """Damping of the least squares: grows with the error (large steps far away, Gauss-Newton close in)."""
    return 1e-4 + 0.05 * np.minimum(pos_err, 0.5)


MAX_STEP_RAD = 0.5  # no joint moves more than this in one iteration


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (B, 3) arrays (np.cross costs ~10 us a call in overhead)."""
    return np.stack(
        (
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ),
        axis=1,
    )


def _flat(m: np.ndarray) -> tuple[float, ...]:
    """A 4x4 rigid transform as (R row-major, t): 12 floats."""
    return tuple(m[:3, :3].ravel().tolist()) + tuple(m[:3, 3].tolist())


def _compose(x, y, z, a, b, c, d, e, f, g, h, i, m):
    """(t, R) @ m for a transform in plain floats (t = x, y, z; R = a..i row-major; m as _flat)."""
    m0, m1, m2, m3, m4, m5, m6, m7, m8, tx, ty, tz = m
    return (
        x + a * tx + b * ty + c * tz,
        y + d * tx + e * ty + f * tz,
        z + g * tx + h * ty + i * tz,
        a * m0 + b * m3 + c * m6,
        a * m1 + b * m4 + c * m7,
        a * m2 + b * m5 + c * m8,
        d * m0 + e * m3 + f * m6,
        d * m1 + e * m4 + f * m7,
        d * m2 + e * m5 + f * m8,
        g * m0 + h * m3 + i * m6,
        g * m1 + h * m4 + i * m7,
        g * m2 + h * m5 + i * m8,
    )


class ChainKinematics:
    """Forward kinematics and the geometric Jacobian of a pytorch-kinematics serial chain, in numpy.

    pytorch-kinematics parses the URDF and holds the structure; this evaluates it.
    For one configuration a torch call costs several times this path (both measured by
    ``python bench/ik.py``: ``jacobian_one_config_ms``), and the IK loop at sensor rate
    needs the difference. ``tests/test_robot.py`` pins both to the same numbers.
    """

    def __init__(self, chain):
        self.steps = []  # (joint offset (4,4) or None, (K, K@K) or None, link offset (4,4) or None)
        for name in chain.get_frame_names(exclude_fixed=False):  # root to tool, in chain order
            f = chain.find_frame(name)
            jo = f.joint.offset.get_matrix()[0].numpy() if f.joint.offset is not None else None
            lo = f.link.offset.get_matrix()[0].numpy() if f.link.offset is not None else None
            if f.joint.joint_type not in ("revolute", "fixed"):
                raise ValueError(f"joint type {f.joint.joint_type!r} is not supported here")
            rot = None
            if f.joint.joint_type == "revolute":
                x, y, z = f.joint.axis.numpy()
                K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
                rot = (K, K @ K, np.array([x, y, z]))
            ident = lambda m: m is None or np.allclose(m, np.eye(4), atol=1e-15)
            self.steps.append((None if ident(jo) else jo, rot, None if ident(lo) else lo))
        self.dof = sum(1 for _, r, _ in self.steps if r is not None)
        # the same chain for _single: the constant transform before each joint (offsets merged), its axis
        self._segments, const = [], np.eye(4)
        for jo, rot, lo in self.steps:
            const = const if jo is None else const @ jo
            if rot is not None:
                self._segments.append((_flat(const), tuple(rot[2].tolist())))
                const = np.eye(4)
            const = const if lo is None else const @ lo
        self._tail = _flat(const)

    def fk_all(self, q: np.ndarray) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """``T_base_tool`` (B, 4, 4) and each joint's (position (B, 3), axis (B, 3)) in the base frame."""
        q = np.atleast_2d(q)
        b = len(q)
        T = np.zeros((b, 4, 4))
        T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = T[:, 3, 3] = 1.0
        joints = []
        i = 0
        s_all, c_all = np.sin(q), 1.0 - np.cos(q)
        for jo, rot, lo in self.steps:
            if jo is not None:
                T = T @ jo
            if rot is not None:
                K, KK, axis = rot
                R = T[:, :3, :3]
                joints.append((T[:, :3, 3].copy(), R @ axis))
                Rj = np.eye(3) + s_all[:, i, None, None] * K + c_all[:, i, None, None] * KK
                T[:, :3, :3] = R @ Rj
                i += 1
            if lo is not None:
                T = T @ lo
        return T, joints

    def _single(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One configuration in plain floats: ~15 us for the iiwa against ~55 us through 4x4
        numpy products, whose per-call overhead dominates at this size (the controller and
        the IK call it every tick)."""
        a, b, c, d, e, f, g, h, i = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        x = y = z = 0.0
        pos, axes = [], []
        for k, (m, (ux, uy, uz)) in enumerate(self._segments):
            x, y, z, a, b, c, d, e, f, g, h, i = _compose(x, y, z, a, b, c, d, e, f, g, h, i, m)
            pos.append((x, y, z))
            co, si = math.cos(q[k]), math.sin(q[k])
            if ux == 0.0 and uy == 0.0 and uz == 1.0:  # the usual URDF axis: turn the first two columns
                axes.append((c, f, i))
                a, b = co * a + si * b, co * b - si * a
                d, e = co * d + si * e, co * e - si * d
                g, h = co * g + si * h, co * h - si * g
            else:
                axes.append((a * ux + b * uy + c * uz, d * ux + e * uy + f * uz, g * ux + h * uy + i * uz))
                v = 1.0 - co  # Rodrigues: I + sin K + (1 - cos) K K
                turn = (
                    1 + v * (ux * ux - 1),
                    -si * uz + v * ux * uy,
                    si * uy + v * ux * uz,
                    si * uz + v * ux * uy,
                    1 + v * (uy * uy - 1),
                    -si * ux + v * uy * uz,
                    -si * uy + v * ux * uz,
                    si * ux + v * uy * uz,
                    1 + v * (uz * uz - 1),
                    0.0,
                    0.0,
                    0.0,
                )
                x, y, z, a, b, c, d, e, f, g, h, i = _compose(x, y, z, a, b, c, d, e, f, g, h, i, turn)
        x, y, z, a, b, c, d, e, f, g, h, i = _compose(x, y, z, a, b, c, d, e, f, g, h, i, self._tail)
        lin = [
            (ay * (z - pz) - az * (y - py), az * (x - px) - ax * (z - pz), ax * (y - py) - ay * (x - px))
            for (px, py, pz), (ax, ay, az) in zip(pos, axes)
        ]
        J = np.array((*zip(*lin), *zip(*axes)))
        T = np.array(((a, b, c, x), (d, e, f, y), (g, h, i, z), (0.0, 0.0, 0.0, 1.0)))
        return J, T

    def fk(self, q: np.ndarray) -> np.ndarray:
        """``T_base_tool`` (B, 4, 4) at joints ``q`` (B, dof) or (dof,)."""
        q = np.atleast_2d(q)
        if len(q) == 1:
            return self._single(q[0])[1][None]
        return self.fk_all(q)[0]

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Geometric Jacobian (B, 6, dof), linear rows first, and ``T_base_tool`` (B, 4, 4)."""
        q = np.atleast_2d(q)
        if len(q) == 1:
            J, T = self._single(q[0])
            return J[None], T[None]
        T, joints = self.fk_all(q)
        p_ee = T[:, :3, 3]
        J = np.empty((len(T), 6, self.dof))
        for k, (p, a) in enumerate(joints):
            J[:, :3, k] = _cross(a, p_ee - p)
            J[:, 3:, k] = a
        return J, T


def chain_of(arm: ArmModel):
    """The pytorch-kinematics chain of ``arm``'s tool tip and its numpy evaluator, built once per arm."""
    return _chain(arm.kinematic_text)


@lru_cache(maxsize=16)
def _chain(kinematic_text: str):
    import pytorch_kinematics as pk

    chain = pk.build_serial_chain_from_urdf(kinematic_text.encode(), TOOL_LINK, MOUNT_LINK)
    chain = chain.to(dtype=torch.float64)
    return chain, ChainKinematics(chain)


ORIENTATION_STALL_RAD = 1e-6  # a weighted solve whose orientation error shrinks less than this a step is done


class IKSolver:
    """IK for the tool tip of one arm (the default arm when None); reuse it (the chain is built once)."""

    def __init__(
        self,
        arm: ArmModel | None = None,
        limits=None,
        max_iter: int = 60,
        restarts: int = 24,
        seed: int = 0,
    ):
        self.arm = arm or default_arm()
        self.chain, self.kin = chain_of(self.arm)
        self.dof = self.kin.dof
        self.weighted = self.dof < 6  # position first, then what orientation the chain allows
        self._last = None  # (q, J, T) of the last single-configuration evaluation
        self.limits = limits or self.arm.limits
        self.max_iter = max_iter
        self.restarts = restarts
        self.rng = np.random.default_rng(seed)

    # -- kinematics ------------------------------------------------------------
    def fk(self, q: np.ndarray) -> np.ndarray:
        """``T_base_tool`` (4, 4) for joints ``q`` (dof,); or (B, 4, 4) for (B, dof)."""
        m = self.kin.fk(q)
        return m[0] if np.ndim(q) == 1 else m

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Geometric Jacobian (B, 6, dof) (linear rows first) and ``T_base_tool`` (B, 4, 4)."""
        return self.kin.jacobian(q)

    def jacobian_torch(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The same from pytorch-kinematics itself (the reference the numpy path is tested against)."""
        J, T = self.chain.jacobian(torch.as_tensor(np.atleast_2d(q)), ret_eef_pose=True)
        T = T.get_matrix() if hasattr(T, "get_matrix") else T
        return J.numpy(), T.numpy()

    def manipulability(self, q: np.ndarray) -> float:
        """Yoshikawa's manipulability sqrt(det(J J^T)) at joints ``q`` (rad); 0 at a singularity."""
        J, _ = self.jacobian(q)
        return float(np.sqrt(max(np.linalg.det(J[0] @ J[0].T), 0.0)))

    # -- solving ---------------------------------------------------------------
    def solve(
        self,
        pos: np.ndarray,
        quat_xyzw: np.ndarray | None = None,
        seed_q: np.ndarray | None = None,
        restarts: int | None = None,
    ) -> IKResult:
        """Joints that put the tool tip at ``pos`` (and orientation ``quat_xyzw`` if given), from
        ``seed_q``; if that does not converge, from ``restarts`` random seeds at once (None: the
        solver's own number, 0: none)."""
        t0 = time.perf_counter()
        pos, R_goal = self._goal(pos, quat_xyzw)
        lo, hi = self.limits.lower, self.limits.upper
        start = np.minimum(np.maximum(np.asarray(seed_q if seed_q is not None else np.zeros(self.dof), float), lo), hi)
        best = self._dls(start[None], pos, R_goal)
        n = self.restarts if restarts is None else int(restarts)
        ran = 0
        if not best.ok[0] and n > 0:
            ran = n
            many = self._dls(self.rng.uniform(lo, hi, (n, self.dof)), pos, R_goal)
            cand = np.flatnonzero(many.ok)
            if len(cand):
                # of the solutions, the one closest to the warm start: no needless jumps
                best = many.take(int(cand[np.argmin(np.abs(many.q[cand] - start).sum(1))]))
            else:
                score = many.pos_err + 0.1 * many.rot_err
                k = int(np.argmin(score))
                if score[k] < best.pos_err[0] + 0.1 * best.rot_err[0]:
                    best = many.take(k)
        if self.weighted and R_goal is not None and not best.ok[0]:
            # position first: where the orientation cannot be had with it, the position alone
            # from the closest joints found, keeping what orientation they have
            alone = self._dls(best.q, pos, None)
            if alone.ok[0]:
                J, T, _, pe, re_ = self._errors(alone.q, pos, R_goal)
                best = _Seeds(alone.q, best.iterations + alone.iterations, np.array([True]), pe, re_, J)
        return self._result(best, t0, ran)

    def solve_many(self, seeds: np.ndarray, pos: np.ndarray, quat_xyzw: np.ndarray | None = None) -> list[IKResult]:
        """One damped-least-squares run from each of ``seeds`` (B, dof) at once, no restarts:
        the batch stops at the first iteration where any seed converges."""
        t0 = time.perf_counter()
        pos, R_goal = self._goal(pos, quat_xyzw)
        lo, hi = self.limits.lower, self.limits.upper
        out = self._dls(np.minimum(np.maximum(np.atleast_2d(np.asarray(seeds, float)), lo), hi), pos, R_goal)
        return [self._result(out.take(k), t0, 0) for k in range(len(out.q))]

    @staticmethod
    def _goal(pos, quat_xyzw) -> tuple[np.ndarray, np.ndarray | None]:
        pos = np.asarray(pos, float)
        if pos.shape != (3,) or not np.isfinite(pos).all():
            raise ValueError(f"IK goal position must be 3 finite numbers, got {pos!r}")
        if quat_xyzw is None:
            return pos, None
        quat_xyzw = np.asarray(quat_xyzw, float)
        if quat_xyzw.shape != (4,) or not np.isfinite(quat_xyzw).all() or quat_xyzw @ quat_xyzw < 1e-18:
            raise ValueError(f"IK goal quaternion must be 4 finite numbers (xyzw), got {quat_xyzw!r}")
        return pos, quat_xyzw_to_matrix(quat_xyzw)

    def _result(self, s: _Seeds, t0: float, restarts: int) -> IKResult:
        J = s.J[0][:3] if self.weighted else s.J[0]  # under six joints: the position task's (the full J is singular)
        manip = float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))
        return IKResult(
            s.q[0],
            bool(s.ok[0]),
            float(s.pos_err[0]),
            float(s.rot_err[0]),
            manip,
            int(s.iterations),
            (time.perf_counter() - t0) * 1e3,
            restarts,
        )

    def _evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Jacobian and pose at ``q``; a tracking solve starts where the last one ended, so the
        last single-configuration evaluation is kept and reused (one evaluation a solve saved)."""
        if len(q) == 1 and self._last is not None and np.array_equal(q[0], self._last[0]):
            return self._last[1], self._last[2]
        J, T = self.jacobian(q)
        if len(q) == 1:
            self._last = (q[0].copy(), J, T)
        return J, T

    def _errors(self, q: np.ndarray, pos: np.ndarray, R_goal: np.ndarray | None):
        """(J, T, e, position errors, rotation errors) at joints ``q`` (B, dof)."""
        J, T = self._evaluate(q)
        e_p = pos - T[:, :3, 3]
        e_r = rotation_error(R_goal, T[:, :3, :3]) if R_goal is not None else np.zeros_like(e_p)
        if self.weighted and R_goal is not None:
            e_r = _pointing(e_r, T[:, :3, 2])
        e = np.concatenate((e_p, e_r), axis=1) if R_goal is not None else e_p
        pe = np.sqrt(np.einsum("ij,ij->i", e_p, e_p))  # np.linalg.norm: ~5 us a call at this size
        re_ = np.sqrt(np.einsum("ij,ij->i", e_r, e_r))
        return J, T, e, pe, re_

    def _dls(self, q: np.ndarray, pos: np.ndarray, R_goal: np.ndarray | None) -> _Seeds:
        """Damped least squares from seeds ``q`` (B, dof), joint limits kept by clamping each step.
        One seed takes :meth:`_dls_one`, the same steps on 1-D arrays: it is the tracking solve of
        every tick, where the batch's reshapes cost more than its arithmetic."""
        if len(q) == 1:
            return self._dls_one(q, pos, R_goal)
        lo, hi = self.limits.lower, self.limits.upper
        q = q.copy()
        weighted = self.weighted and R_goal is not None
        rows = slice(0, 6) if R_goal is not None else slice(0, 3)
        prev = np.full(len(q), np.inf)
        for it in range(1, self.max_iter + 1):
            J, T, e, pe, re_ = self._errors(q, pos, R_goal)
            ok = self._met(pe, re_, prev)
            if ok.any():
                return _Seeds(q, it, ok, pe, re_, J)
            prev = re_
            lam2 = _damping(pe)[:, None, None] ** 2
            step_of = partial(_batch_step, e=e, lam2=lam2, axis=T[:, :3, 2], weighted=weighted, rows=rows)
            dq = _within_limits(step_of, J, q, lo, hi) if weighted else step_of(J)
            step = np.abs(dq).max(axis=1, keepdims=True)
            dq *= np.minimum(1.0, MAX_STEP_RAD / np.maximum(step, 1e-12))
            q = np.minimum(np.maximum(q + dq, lo), hi)
        J, _, _, pe, re_ = self._errors(q, pos, R_goal)  # the errors of the joints returned
        return _Seeds(q, self.max_iter, self._met(pe, re_, prev), pe, re_, J)

    def _met(self, pe: np.ndarray, re_: np.ndarray, prev: np.ndarray) -> np.ndarray:
        """Which seeds meet the task: the position, and the orientation (a weighted task: as far
        as it goes, i.e. its error no longer shrinking)."""
        return (pe < POS_TOL) & ((re_ < ROT_TOL) | (self.weighted & (prev - re_ < ORIENTATION_STALL_RAD)))

    def _dls_one(self, q: np.ndarray, pos: np.ndarray, R_goal: np.ndarray | None) -> _Seeds:
        lo, hi = self.limits.lower, self.limits.upper
        q = q[0].copy()
        e_r = np.zeros(3)
        weighted = self.weighted and R_goal is not None
        prev = math.inf
        for it in range(1, self.max_iter + 1):
            J, T = self._evaluate(q[None])
            J, T = J[0], T[0]
            e_p = pos - T[:3, 3]
            if R_goal is not None:
                e_r = _rotation_error_one(R_goal @ T[:3, :3].T)
                if weighted:
                    e_r = _pointing(e_r[None], T[None, :3, 2])[0]
                e = np.concatenate((e_p, e_r))
            else:
                e = e_p
            pe, re_ = math.sqrt(e_p @ e_p), math.sqrt(e_r @ e_r)
            if pe < POS_TOL and (re_ < ROT_TOL or (weighted and prev - re_ < ORIENTATION_STALL_RAD)):
                return _Seeds(q[None], it, np.array([True]), np.array([pe]), np.array([re_]), J[None])
            prev = re_
            lam = float(_damping(pe))
            step_of = partial(_one_step, e=e, lam=lam, axis=T[:3, 2], weighted=weighted, full=R_goal is not None)
            dq = _within_limits(step_of, J, q, lo, hi) if weighted else step_of(J)
            step = float(np.abs(dq).max())
            if step > MAX_STEP_RAD:
                dq *= MAX_STEP_RAD / step
            q = np.minimum(np.maximum(q + dq, lo), hi)
        J, _, _, pe, re_ = self._errors(q[None], pos, R_goal)  # the errors of the joints returned
        return _Seeds(q[None], self.max_iter, self._met(pe, re_, np.array([prev])), pe, re_, J)


ORIENTATION_DAMPING = 0.05  # of the orientation step in the position task's null space


def _batch_step(J: np.ndarray, e: np.ndarray, lam2: np.ndarray, axis: np.ndarray, weighted: bool, rows: slice):
    """One damped step for each of B chains: J (B, 6, dof), e (B, 3 or 6), lam2 (B, 1, 1)."""
    if weighted:
        return _weighted_step(J, e, lam2, axis)
    Jr = J[:, rows]
    JJt = Jr @ Jr.transpose(0, 2, 1) + lam2 * np.eye(Jr.shape[1])
    return (Jr.transpose(0, 2, 1) @ np.linalg.solve(JJt, e[:, :, None]))[:, :, 0]


def _one_step(J: np.ndarray, e: np.ndarray, lam: float, axis: np.ndarray, weighted: bool, full: bool):
    """The same step for one chain on 1-D arrays: J (6, dof); ``full``: position and orientation."""
    if weighted:
        return _weighted_step(J[None], e[None], np.array([[[lam * lam]]]), axis[None])[0]
    Jr = J if full else J[:3]
    JJt = Jr @ Jr.T
    JJt.flat[:: len(JJt) + 1] += lam * lam
    return Jr.T @ np.linalg.solve(JJt, e)


def _within_limits(step_of, J: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``step_of(J)``, solved again without the joints it pushes into their limits (see
    :func:`_pinned`) until it pushes no other: the rest of the chain does their share.

    Only the weighted task (under six joints) takes it: a chain with joints to spare gets past a
    limit by clamping, and taking the joint out there sends a seven-joint solve to another branch,
    one the controller's straight joint line to it may not reach inside the workspace box."""
    dq = step_of(J)
    pinned = _pinned(q, dq, lo, hi)
    while pinned.any():
        dq = np.where(pinned, 0.0, step_of(np.where(pinned[..., None, :], 0.0, J)))
        more = _pinned(q, dq, lo, hi) & ~pinned
        if not more.any():
            break
        pinned |= more
    return dq


def _pinned(q: np.ndarray, dq: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The joints at a limit that the step ``dq`` pushes further into it. Clamped each iteration,
    they would take their share of every step and give nothing back: the solve stalls short of
    a goal the other joints can reach (the SO-101's wrist at its limit, 0.6 mm off, for 60 steps)."""
    return ((q >= hi - 1e-9) & (dq > 0)) | ((q <= lo + 1e-9) & (dq < 0))


def _pointing(e_r: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The rotation errors (B, 3) without their part about the tool axes (B, 3): what a chain of
    fewer than six joints is asked for is where the tool points, its turn about its own axis
    left free (a five-joint arm's roll joint sets it, within its limits)."""
    return e_r - np.einsum("ij,ij->i", e_r, axis)[:, None] * axis


def _weighted_step(J: np.ndarray, e: np.ndarray, lam2: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """One step of the weighted task for each of B chains: the damped step for the position error
    ``e[:, :3]``, plus the pointing step ``e[:, 3:]`` asks for (see :func:`_pointing`; ``axis``
    (B, 3) the tool axes), projected into the position task's null space (a step the position
    does not feel). J (B, 6, dof), lam2 (B, 1, 1)."""
    Jp, Jr = J[:, :3], J[:, 3:]
    Jr = Jr - axis[:, :, None] * np.einsum("bi,bik->bk", axis, Jr)[:, None, :]  # no turn about the tool axis
    JpT = Jp.transpose(0, 2, 1)
    pinv = JpT @ np.linalg.inv(Jp @ JpT + lam2 * np.eye(3))  # (B, dof, 3)
    dq1 = (pinv @ e[:, :3, None])[:, :, 0]
    N = np.eye(J.shape[2]) - pinv @ Jp
    JrN = Jr @ N
    rest = e[:, 3:] - (Jr @ dq1[:, :, None])[:, :, 0]
    A = JrN @ JrN.transpose(0, 2, 1) + ORIENTATION_DAMPING**2 * np.eye(3)
    dq2 = (N @ JrN.transpose(0, 2, 1) @ np.linalg.solve(A, rest[:, :, None]))[:, :, 0]
    return dq1 + dq2
