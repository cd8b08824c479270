"""The dashboard's robot view: what a picture costs, and what it does to the 100 Hz loop.

Runs the dashboard's demo headless (textual's test driver, 150x45, real time) twice, with the
robot view and without, and measures per tick the loop's own work (the stages' wall time plus
the view's copy of the scene's state, on the loop's thread): p50, p99, max. Also: the renderer
process's time per picture, the copy's time, the pictures per second, and the dashboard
thread's time to turn a picture into half-block cells.

    python bench/robot_view.py [--seconds 20] [--quick]

The last line is one JSON object of the figures.
"""

import asyncio
import os
import sys
import time

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.ui import robotview
from gesturefsm.ui.dashboard import Dashboard, demo

ap = bench_parser(__doc__)
ap.add_argument("--seconds", type=float, default=20.0, help="of each run (real time)")
args = ap.parse_args()
seconds = 0.5 if args.quick else args.seconds
# the loop settles before a measured run; a smoke run only waits for its first ticks
settle_s = 0.0 if args.quick else 2.0

copy_ms: dict[float, float] = {}  # wall time: the copy's own work and any wait for the GIL
copy_cpu_ms: list[float] = []  # the loop thread's CPU time in the copy: its own work
_observe = robotview.RobotView.observe


def timed_observe(self, tick):
    before, t0, c0 = self._next, time.perf_counter(), time.thread_time()
    _observe(self, tick)
    if self._next != before:  # this tick copied (the others return at once)
        copy_ms[tick.t] = (time.perf_counter() - t0) * 1e3
        copy_cpu_ms.append((time.thread_time() - c0) * 1e3)


robotview.RobotView.observe = timed_observe


async def one(view: bool) -> dict:
    copy_ms.clear()
    copy_cpu_ms.clear()
    loop, source = demo(realtime=True)
    ticks: list[tuple[float, float]] = []
    loop.engine.observers.append(lambda tick: ticks.append((tick.t, sum(tick.stage_ms.values()))))
    app = Dashboard(loop, source, robot_view=view)
    async with app.run_test(size=(150, 45)):
        await asyncio.sleep(settle_s)
        for _ in range(1200):
            if ticks:
                break
            await asyncio.sleep(0.05)
        if view:  # the renderer process starts: measure once it draws
            for _ in range(1200):
                if app.view.frames:
                    break
                await asyncio.sleep(0.1)
        n0, f0, w0 = len(ticks), app.view.frames if view else 0, time.perf_counter()
        await asyncio.sleep(seconds)
        n1, f1, w1 = len(ticks), app.view.frames if view else 0, time.perf_counter()
        text_ms = None
        if view:
            t0 = time.perf_counter()
            for _ in range(10):
                robotview.half_blocks(app.view.image)
            text_ms = (time.perf_counter() - t0) / 10 * 1e3
            render_ms = app.view.render_ms
    loop.stop()
    work = np.array([ms + copy_ms.get(t, 0.0) for t, ms in ticks[n0:n1]])
    out = {
        "tick_p50_ms": round(float(np.percentile(work, 50)), 3),
        "tick_p99_ms": round(float(np.percentile(work, 99)), 3),
        "tick_max_ms": round(float(work.max()), 3),
        "loop_hz": round((n1 - n0) / (w1 - w0), 1),
    }
    if view:
        copies = list(copy_ms.values())
        out.update(
            {
                "pictures_per_s": round((f1 - f0) / (w1 - w0), 2),
                "render_ms_last": round(render_ms, 2),
                "copy_state_ms_mean": round(float(np.mean(copies)), 3) if copies else None,
                "copy_state_cpu_ms_mean": round(float(np.mean(copy_cpu_ms)), 3) if copy_cpu_ms else None,
                "half_blocks_ms": round(text_ms, 2),
            }
        )
    return out


async def main() -> dict:
    off = await one(False)
    on = await one(True)
    return {
        "seconds": seconds,
        "load_avg_1min": round(os.getloadavg()[0], 2),
        **{f"{k}_view_off": v for k, v in off.items()},
        **{f"{k}_view_on": v for k, v in on.items()},
    }


figures = asyncio.run(main())
print(
    f"tick p99 {figures['tick_p99_ms_view_off']} ms without the view, {figures['tick_p99_ms_view_on']} ms with it; "
    f"{figures['pictures_per_s_view_on']} pictures/s, {figures['render_ms_last_view_on']} ms each in the renderer "
    f"process, {figures['copy_state_ms_mean_view_on']} ms of copying on the loop's thread "
    f"({figures['copy_state_cpu_ms_mean_view_on']} ms of its CPU)",
    file=sys.stderr,
)
emit(
    "robot_view",
    figures,
    args,
    goals={"tick_p99_ms_view_on": "close to tick_p99_ms_view_off: the view costs the loop only its copy"},
)
