"""IK measurements: random reachable goals in the three workspaces, cold and warm,
against pybullet's own ``calculateInverseKinematics``; and the thesis's plane test."""

from __future__ import annotations

import time

import numpy as np

from gesturefsm.robot.ik import IKSolver, matrix_to_quat_xyzw, quat_xyzw_to_matrix, rotation_error
from gesturefsm.robot.mapping import DEFAULT_WORKSPACES
from gesturefsm.robot.armfit import arm_home
from gesturefsm.robot.armfile import default_arm


def reachable_goals(
    ik: IKSolver, n: int, seed: int = 0, scale: float = 1.0
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(q, position, quaternion) of random configurations whose tool lies in a workspace box (the
    iiwa's boxes, scaled by ``scale`` about the base for another arm)."""
    from dataclasses import replace

    rng = np.random.default_rng(seed)
    boxes = [
        replace(w, box_start=w.box_start * scale, box_size=w.box_size * scale) for w in DEFAULT_WORKSPACES.values()
    ]
    out = []
    while len(out) < n:
        q = rng.uniform(ik.limits.lower * 0.95, ik.limits.upper * 0.95, (256, ik.dof))
        T = ik.fk(q)
        for k in range(len(q)):
            p = T[k, :3, 3]
            if any(ws.contains(p) for ws in boxes):
                out.append((q[k], p, matrix_to_quat_xyzw(T[k, :3, :3])))
                if len(out) == n:
                    break
    return out


def _summary(rows):
    ms = np.array([r[0] for r in rows])
    ok = np.array([r[1] for r in rows])
    pe = np.array([r[2] for r in rows])
    re_ = np.array([r[3] for r in rows])
    return {
        "p50_ms": round(float(np.percentile(ms, 50)), 3),
        "p99_ms": round(float(np.percentile(ms, 99)), 3),
        "success_rate": round(float(ok.mean()), 4),
        "max_pos_err_m": float(pe[ok].max()) if ok.any() else None,
        "max_rot_err_rad": float(re_[ok].max()) if ok.any() else None,
    }


def bench_ik(n: int = 300, seed: int = 0, warm_noise_rad: float = 0.02, arm=None) -> dict:
    """Solve ``n`` random reachable goals warm (seeded near the answer) and cold (from home),
    and with pybullet: speed, convergence and errors of each, plus the Jacobian's time (ms).
    ``arm``: an :class:`~gesturefsm.robot.model.ArmModel` (None: the iiwa), its goals in the
    workspaces fitted to its reach."""
    from gesturefsm.robot.armfit import scene_scale

    ik = IKSolver(arm, seed=seed)
    rng = np.random.default_rng(seed + 1)
    goals = reachable_goals(ik, n, seed, scene_scale(ik.arm))
    warm, cold = [], []
    for q, p, quat in goals:
        r = ik.solve(p, quat, seed_q=q + rng.normal(0, warm_noise_rad, ik.dof))  # tracking: the last solution
        warm.append((r.ms, r.converged, r.pos_err_m, r.rot_err_rad))
        r = ik.solve(p, quat, seed_q=arm_home(ik.arm))
        cold.append((r.ms, r.converged, r.pos_err_m, r.rot_err_rad))
    return {
        "warm": _summary(warm),
        "cold": _summary(cold),
        "pybullet": _pybullet(ik, goals),
        "goals": n,
        "jacobian_one_config_ms": _jacobian_ms(ik, [q for q, _, _ in goals]),
    }


def _jacobian_ms(ik: IKSolver, qs, repeat: int = 3) -> dict:
    """The Jacobian and pose of one configuration: pytorch-kinematics' own call against our numpy
    evaluation of its chain (what the IK loop calls several times a tick). Median of ``repeat``."""
    import time

    out = {}
    for name, fn in (("pytorch_kinematics", ik.jacobian_torch), ("numpy", ik.jacobian)):
        runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            for q in qs:
                fn(q[None])
            runs.append((time.perf_counter() - t0) / len(qs) * 1e3)
        out[name] = round(float(np.median(runs)), 4)
    return out


def _pybullet(ik: IKSolver, goals) -> dict:
    from gesturefsm.robot.bullet import connect

    p, cid = connect()
    try:
        from gesturefsm.robot.bullet import body_indices
        from gesturefsm.robot.model import TOOL_LINK

        arm = ik.arm
        from gesturefsm.robot.bullet import load_urdf

        robot = load_urdf(p, arm.urdf_file(), cid, useFixedBase=True)
        by_joint, by_link = body_indices(p, robot, cid)
        joints, tool = [by_joint[n] for n in arm.joint_names], by_link[TOOL_LINK]
        home = arm_home(arm)
        lo, hi = ik.limits.lower.tolist(), ik.limits.upper.tolist()
        rows = []
        for q, pos, quat in goals:
            for j, v in zip(joints, home):
                p.resetJointState(robot, j, float(v), physicsClientId=cid)
            t0 = time.perf_counter()
            sol = p.calculateInverseKinematics(
                robot,
                tool,
                pos.tolist(),
                quat.tolist(),
                lowerLimits=lo,
                upperLimits=hi,
                jointRanges=[h - l for l, h in zip(lo, hi)],
                restPoses=home.tolist(),
                maxNumIterations=100,
                residualThreshold=1e-5,
                physicsClientId=cid,
            )
            ms = (time.perf_counter() - t0) * 1e3
            T = ik.fk(np.array(sol[: ik.dof]))
            pe = float(np.linalg.norm(T[:3, 3] - pos))
            re_ = float(np.linalg.norm(rotation_error(quat_xyzw_to_matrix(quat), T[None, :3, :3])[0]))
            rows.append((ms, pe < 1e-3 and re_ < np.radians(1), pe, re_))
        out = _summary(rows)
        out["median_pos_err_m"] = float(np.median([r[2] for r in rows]))
        return out
    finally:
        p.disconnect(physicsClientId=cid)


def plane_test(z: float = 0.1, step: float = 0.1, quat=(1.0, 0.0, 0.0, 0.0)) -> dict:
    """Thesis fig. 7.8: position error over a grid at height ``z`` on one side of the robot."""
    ik = IKSolver()
    xs = np.round(np.arange(0.2, 0.9 + 1e-9, step), 3)
    ys = np.round(np.arange(-0.6, 0.6 + 1e-9, step), 3)
    err = np.zeros((len(ys), len(xs)))
    seed = arm_home(default_arm())
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            r = ik.solve(np.array([x, y, z]), np.array(quat), seed_q=seed)
            T = ik.fk(r.q)
            err[i, j] = np.linalg.norm(T[:3, 3] - [x, y, z])
    return {"z": z, "xs": xs.tolist(), "ys": ys.tolist(), "pos_err_m": err.tolist()}


def plane_text(plane: dict) -> str:
    """A plane test as a text table of position errors (mm) over x and y; '--' above 10 mm."""
    lines = [
        f"plane test at z = {plane['z']} m, tool down: position error (mm); '--' = above 10 mm",
        "  y\\x " + "".join(f"{x:6.2f}" for x in plane["xs"]),
    ]
    for y, row in zip(plane["ys"], plane["pos_err_m"]):
        lines.append(f"{y:6.2f} " + "".join(f"{e * 1e3:6.2f}" if e < 0.01 else "    --" for e in row))
    return "\n".join(lines)


def plane_plot(plane: dict, path: str) -> None:
    """Draw a plane test's position errors (mm, clipped at 10) as an image saved to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    err = np.array(plane["pos_err_m"]) * 1e3
    fig, ax = plt.subplots(figsize=(6, 6))
    im = ax.imshow(
        np.minimum(err, 10),
        origin="lower",
        cmap="viridis",
        extent=[plane["xs"][0], plane["xs"][-1], plane["ys"][0], plane["ys"][-1]],
    )
    fig.colorbar(im, label="position error, mm (clipped at 10)")
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_title(f"IK plane test at z = {plane['z']} m (thesis fig. 7.8)")
    fig.savefig(path, dpi=120)
    plt.close(fig)
