"""A simulated user study (thesis 7.3, tables 7.3-7.5): many seeded operators, one scenario.

Runs are independent, so they run in parallel: local worker processes by default,
or a Ray cluster (``--ray ADDRESS``; ``local`` starts a one-machine cluster) for
sweeps larger than one machine. Results are the same either way: each run is seeded.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from gesturefsm.errors import DeviceError

# the pose each dynamic gesture is made with: seeing it is no wrong detection
GESTURE_POSE = {"pin": "point", "touch": "point", "circle_cw": "point", "circle_ccw": "point",
                **{f"swipe_{d}": "open_hand" for d in ("left", "right", "up", "down", "forward", "back")}}


def _quiet_worker() -> None:
    """Workers report through return values (errors included); what they would print
    (pybullet's banner) goes nowhere."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)


def _one(args: tuple) -> dict:
    path, seed, skill = args
    from gesturefsm.scenario.runner import run
    from gesturefsm.scenario.spec import load_scenario

    sc = load_scenario(path)
    r = run(sc, seed=seed, skill=skill)
    expected = {"open_hand"}  # the hand starts open
    for step in sc.operator.get("script", []):
        name = step.get("pose") or step.get("hold") or step.get("gesture")
        expected |= {name, GESTURE_POSE.get(name)}
    wrong = {g: n for g, n in r.gestures.items() if g not in expected}
    return {"operator": seed, "skill": skill, "success": r.success, "task_s": r.task_s, "sim_s": round(r.sim_s, 2),
            "wall_s": round(r.wall_s, 3), "gestures": r.gestures, "wrong_detections": sum(wrong.values()),
            "failed": [o.criterion for o in r.criteria if not o.ok]}


def run_study(path: str, operators: int, workers: int = 0, ray_address: str | None = None,
              skills: list[str] = ("default",), seed0: int = 0) -> dict:
    jobs = [(str(path), seed0 + i, skills[i % len(skills)]) for i in range(operators)]
    if ray_address:
        rows = _ray(jobs, ray_address)
    else:
        workers = workers or os.cpu_count() or 1
        if workers == 1 or operators == 1:
            rows = [_one(j) for j in jobs]
        else:
            with ProcessPoolExecutor(max_workers=min(workers, operators), initializer=_quiet_worker) as pool:
                rows = list(pool.map(_one, jobs))
    ok = [r for r in rows if r["success"]]
    times = [r["task_s"] for r in ok]
    gestures: dict[str, int] = {}
    for r in rows:
        for g, n in r["gestures"].items():
            gestures[g] = gestures.get(g, 0) + n
    return {"scenario": str(path), "operators": rows, "success_rate": len(ok) / max(len(rows), 1),
            "task_s_mean": float(np.mean(times)) if times else None,
            "task_s_median": float(np.median(times)) if times else None,
            "gestures": gestures, "wrong_detections": sum(r["wrong_detections"] for r in rows),
            "sim_s": round(sum(r["sim_s"] for r in rows), 2), "wall_s": round(sum(r["wall_s"] for r in rows), 2)}


def _ray(jobs: list, address: str) -> list:
    try:
        import ray
    except ImportError:
        raise DeviceError("--ray needs Ray: pip install 'gesturefsm[cluster]'") from None
    started = not ray.is_initialized()
    if address == "local":  # a one-machine Ray cluster (Ray >= 2.54 has no "local mode" any more)
        ray.init(include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    else:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    try:
        remote = ray.remote(_one)
        return ray.get([remote.remote(j) for j in jobs])
    finally:
        if started:
            ray.shutdown()


def study_text(out: dict) -> str:
    lines = [f"study of {out['scenario']}: {len(out['operators'])} operators",
             f"{'operator':>8} {'skill':>8} {'success':>8} {'time s':>7} {'wrong':>6}  gestures detected"]
    for r in out["operators"]:
        t = f"{r['task_s']:.1f}" if r["task_s"] is not None else "-"
        g = ", ".join(f"{k} {v}" for k, v in sorted(r["gestures"].items()))
        lines.append(f"{r['operator']:>8} {r['skill']:>8} {'yes' if r['success'] else 'NO':>8} {t:>7} "
                     f"{r['wrong_detections']:>6}  {g}")
    mean = f"{out['task_s_mean']:.1f} s" if out["task_s_mean"] is not None else "-"
    lines.append(f"success on the first try: {out['success_rate']:.0%}; mean task time {mean}; "
                 f"wrong detections {out['wrong_detections']}")
    return "\n".join(lines)
