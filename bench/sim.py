"""Simulation speed with the controller in the loop (goal >= 20x real time).

    python bench/sim.py [--seconds S] [--quick]

The tool follows a new goal every control tick (100 Hz), as in live mapping: a
circle of 10 cm radius over the table, tool down; IK runs every tick. The last
line is JSON.
"""

import time

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.robot.controller import Controller
from gesturefsm.robot.scene import load_scene
from gesturefsm.robot.sim import Simulation

ap = bench_parser(__doc__)
ap.add_argument("--seconds", type=float, default=20.0)
args = ap.parse_args()
if args.quick:
    args.seconds = 3.0

sim = Simulation(load_scene("scenes/all_tasks.yaml"))
ctl = Controller(sim)
down = np.array([1.0, 0, 0, 0])
ticks = int(args.seconds / sim.period)
errs, ik_ms = [], []
t0 = time.perf_counter()
for k in range(ticks):
    t = k * sim.period
    goal = np.array([0.55 + 0.1 * np.cos(0.5 * t), 0.1 * np.sin(0.5 * t), 0.15])
    st = ctl.set_goal(goal, down)
    if st.ik is not None:
        ik_ms.append(st.ik.ms)
    ctl.tick()
    if k > 200:
        errs.append(np.linalg.norm(sim.tool_pose()[0] - goal))
wall = time.perf_counter() - t0
figures = {
    "realtime_factor": round(sim.time / wall, 1),
    "sim_s": round(sim.time, 2),
    "wall_s": round(wall, 3),
    "ms_per_tick": round(wall / ticks * 1e3, 3),
    "ik_p50_ms": round(float(np.median(ik_ms)), 3),
    "tracking_err_p95_m": round(float(np.percentile(errs, 95)), 4),
}
print(
    f"{figures['sim_s']} s simulated in {figures['wall_s']} s: {figures['realtime_factor']}x real time "
    f"({figures['ms_per_tick']} ms a tick, IK p50 {figures['ik_p50_ms']} ms); "
    f"tool within {figures['tracking_err_p95_m'] * 1000:.1f} mm of a moving goal (p95)"
)
emit("sim", figures, args, goals={"realtime_factor": ">= 20"})
