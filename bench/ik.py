"""IK figures (issue 6): success, p50/p99 ms, max errors, cold and warm, and pybullet's IK.

    python bench/ik.py [--goals N]     (the figures of `gesturefsm bench ik --json`)

Goals: >= 99% success on reachable goals, <= 1 mm and <= 1 degree, warm p50 <= 2 ms.
The last line is JSON.
"""

from gesturefsm.robot import ikbench

from benchlib import bench_parser, emit

ap = bench_parser(__doc__)
ap.add_argument("--goals", type=int, default=300, help="random reachable goals to solve")
args = ap.parse_args()
if args.quick:
    args.goals = 10

out = ikbench.bench_ik(args.goals)
figures = {}
for kind, v in out.items():
    if isinstance(v, dict) and "p50_ms" in v:
        figures[kind] = {k: v[k] for k in ("success_rate", "p50_ms", "p99_ms", "max_pos_err_m", "max_rot_err_rad")}
if not args.quick:
    plane = ikbench.plane_test()
    err = [e for row in plane["pos_err_m"] for e in row]
    figures["plane"] = {
        "cells": len(err),
        "under_1mm": sum(e < 1e-3 for e in err),
        "under_1cm": sum(e < 1e-2 for e in err),
    }
goals = {
    "warm.success_rate": ">= 0.99",
    "warm.max_pos_err_m": "<= 0.001",
    "warm.max_rot_err_rad": "<= 0.0175 (1 degree)",
    "warm.p50_ms": "<= 2",
    "plane.under_1cm": "thesis: every reachable cell < 1 cm",
}
emit("ik", figures, args, goals=goals)
