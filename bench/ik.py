"""IK figures: success, p50/p99 ms, max errors, cold and warm, and pybullet's IK.

    python bench/ik.py [--goals N] [--quick]     (the figures of `gesturefsm bench ik --json`)

Goals: >= 99% success on reachable goals, <= 1 mm and <= 1 degree, warm p50 <= 2 ms.
The last line is JSON.
"""

import sys

from benchlib import bench_parser, emit

from gesturefsm.robot import ikbench

if __name__ == "__main__":
    ap = bench_parser(__doc__)
    ap.add_argument("--goals", type=int, default=300)
    args = ap.parse_args()
    out = ikbench.bench_ik(10 if args.quick else args.goals)
    for k, v in out.items():
        if isinstance(v, dict) and "p50_ms" in v:
            print(
                f"{k:8s} success {v['success_rate']:.1%}  p50 {v['p50_ms']:.2f} ms  p99 {v['p99_ms']:.2f} ms",
                file=sys.stderr,
            )
    goals = {"warm.p50_ms": "<= 2"}
    for k in ("warm", "cold"):  # pybullet's own IK is the comparison, not held to the goals
        goals[f"{k}.success_rate"] = ">= 0.99"
        goals[f"{k}.max_pos_err_m"] = "<= 0.001"
        goals[f"{k}.max_rot_err_rad"] = "<= 0.0175"
    emit("ik", out, args, goals=goals)
