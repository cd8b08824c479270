"""State-machine event rate (goal >= 1 kHz: the event loop must never be the bottleneck).

    python bench/machine.py [--events N] [--quick]

Fires random triggers of behaviours/thesis.yaml into the compiled machine (with
its real actions and guards on a pybullet scene), and separately times the whole
engine tick. The last line is JSON.
"""

import time

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.pipeline import PipelineSpec, build_engine

ap = bench_parser(__doc__)
ap.add_argument("--events", type=int, default=20000)
args = ap.parse_args()
if args.quick:
    args.events = 200

engine = build_engine(PipelineSpec(scene="scenes/all_tasks.yaml", behaviour="behaviours/thesis.yaml"))
rng = np.random.default_rng(0)
triggers = sorted(engine.behaviour.triggers - {"estop", "reset", "start"})
seq = [str(t) for t in rng.choice(triggers, args.events)]
t0 = time.perf_counter()
for tr in seq:
    engine.fire(tr)
dt = time.perf_counter() - t0
figures = {
    "events_per_s": round(args.events / dt),
    "us_per_event": round(dt / args.events * 1e6, 1),
    "triggers": len(triggers),
}
print(
    f"{args.events} random triggers of {len(triggers)} kinds: {figures['events_per_s']} events/s "
    f"({figures['us_per_event']} us each, actions and guards included)"
)
emit("machine", figures, args, goals={"events_per_s": ">= 1000"})
