"""Dashboard rates: the live loop holds 100 Hz and the panels redraw >= 20 times a second together.

    python bench/dashboard.py [--seconds S] [--quick]

Runs the demo headless (textual's test driver, a 140x40 terminal): the loop in its worker
thread posts its ticks to the app (at most ``refresh_hz``, 25), and each message redraws
the panels bound to the app's snapshot. Figures: the loop's simulated ticks per wall second,
and the messages the app handled per second. The last line is JSON.
"""

import asyncio
import time

from benchlib import bench_parser, emit

from gesturefsm.ui.dashboard import Dashboard, demo

ap = bench_parser(__doc__)
ap.add_argument("--seconds", type=float, default=10.0)
args = ap.parse_args()
seconds = 0.5 if args.quick else args.seconds
settle_s = 0.0 if args.quick else 1.0  # a smoke run measures once the loop has ticked and the app redrawn


async def main() -> dict:
    loop, source = demo()
    app = Dashboard(loop, source)
    async with app.run_test(size=(140, 40)) as pilot:
        await pilot.pause(settle_s)
        for _ in range(1200):
            if loop.snapshot is not None and app.refreshes:
                break
            await pilot.pause(0.05)
        r0, t0 = app.refreshes, time.perf_counter()
        ticks0 = loop.snapshot.tick.t
        await asyncio.sleep(seconds)
        dt = time.perf_counter() - t0
        ui_hz = (app.refreshes - r0) / dt
        loop_hz = (loop.snapshot.tick.t - ticks0) / 0.01 / dt
    loop.stop()
    return {"loop_hz": round(loop_hz, 1), "ui_hz": round(ui_hz, 1), "seconds": seconds}


figures = asyncio.run(main())
emit(
    "dashboard",
    figures,
    args,
    goals={"loop_hz": ">= 95 (the sensor's 100 Hz)", "ui_hz": ">= 20"},
    notes={"ui_hz": "messages the app handled a second; the loop posts at most 25"},
)
