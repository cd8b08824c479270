"""Dashboard rates (issue 8): the live loop holds 100 Hz and the UI refreshes >= 20 Hz together.

    python bench/dashboard.py [--seconds S]

Runs the demo headless (textual's test driver, a 140x40 terminal) on this
machine's two cores. The last line is JSON.
"""

import argparse
import asyncio
import json
import time

from gesturefsm.ui.dashboard import Dashboard, demo

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--seconds", type=float, default=10.0)
args = ap.parse_args()


async def main():
    loop, source = demo()
    app = Dashboard(loop, source)
    async with app.run_test(size=(140, 40)) as pilot:
        await pilot.pause(1.0)
        r0, t0 = app.refreshes, time.perf_counter()
        ticks0 = loop.snapshot.tick.t
        await pilot.pause(args.seconds)
        dt = time.perf_counter() - t0
        ui_hz = (app.refreshes - r0) / dt
        loop_hz = (loop.snapshot.tick.t - ticks0) / 0.01 / dt
    loop.stop()
    return {"loop_hz": round(loop_hz, 1), "ui_hz": round(ui_hz, 1), "seconds": args.seconds}


figures = asyncio.run(main())
print(f"live loop {figures['loop_hz']} Hz (sensor 100 Hz), UI {figures['ui_hz']} Hz (goal >= 20)")
print(json.dumps(figures))
