"""The three tasks as simulated user studies: success over seeded operators,
task time, and how much faster than real time a run is (goal: a run <= 1/20 of its
simulated time).

    python bench/scenarios.py [--operators N] [--skills default] [--quick]

Runs one operator at a time (no worker contention in the timing). The last line is JSON.
"""

from benchlib import bench_parser, emit

from gesturefsm.runs.study import run_study

ap = bench_parser(__doc__)
ap.add_argument("--operators", type=int, default=20)
ap.add_argument("--skills", default="default")
args = ap.parse_args()
# a smoke run: one operator on one task (tests/test_scenarios.py runs every task)
tasks = ("button",) if args.quick else ("pick_place", "drawer", "button")
if args.quick:
    args.operators = 1

figures = {}
for task in tasks:
    out = run_study(f"examples/{task}.yaml", args.operators, workers=1, skills=args.skills.split(","))
    factor = out["sim_s"] / out["wall_s"]
    figures[task] = {
        "success_rate": out["success_rate"],
        "task_s_mean": round(out["task_s_mean"] or 0, 2),
        "realtime_factor": round(factor, 1),
        "wall_fraction_of_sim": round(1 / factor, 4),
    }
    print(
        f"{task:10s} success {out['success_rate']:.0%} of {args.operators} ({args.skills}), "
        f"mean task {out['task_s_mean']:.1f} s, {factor:.1f}x real time"
    )
goals = {
    f"{task}.{key}": goal
    for task in tasks
    for key, goal in (("success_rate", ">= 0.95"), ("wall_fraction_of_sim", "<= 0.05"))
}
name = "scenarios" if args.skills == "default" else f"scenarios_{args.skills.replace(',', '_')}"
emit(name, figures, args, goals=goals)
