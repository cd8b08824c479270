"""Soak: the dashboard's live loop, headless, at 100 Hz for a long time.

    python bench/soak.py [--seconds S] [--warmup S] [--quick]

Runs the dashboard's demo (LiveLoop: the all-tasks scene, the thesis behaviours,
the simulated operator, its script replayed over and over) paced at the wall
clock, as the dashboard runs it, with a reader thread taking snapshots at 20 Hz as
the UI does. Measures the process's RSS after the warm-up and at the end (and
every 10 s), each tick's time (engine step plus the loop's snapshot), and missed
ticks: ticks that finished more than one period (10 ms) after their deadline.
Goal: RSS flat within 5 %, no missed tick beyond the machine's noise. Default 10
minutes. The last line is JSON.
"""

from __future__ import annotations

import threading
import time

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.ui.dashboard import demo


def rss_mb() -> float:
    """Resident set size of this process, MB (Linux /proc)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def main() -> tuple[dict, object]:
    ap = bench_parser(__doc__)
    ap.add_argument("--seconds", type=float, default=600.0, help="how long to run after the warm-up (s)")
    ap.add_argument("--warmup", type=float, default=10.0, help="seconds before the first RSS reading")
    args = ap.parse_args()
    if args.quick:
        args.seconds, args.warmup = 2.0, 1.0
    total = args.warmup + args.seconds
    loop, _ = demo(seconds=total, realtime=True)
    op, eng = loop.operator, loop.engine
    dt = eng.arm.period

    frames_until = loop.frames_until

    cycles = [0]

    def cycling(t: float):
        if op.done:  # the script again, from wherever the arm is: the demo never runs out
            op.step_i, op.done, op._step_state = 0, False, {}
            cycles[0] += 1
        return frames_until(t)

    loop.frames_until = cycling
    tick_ms: list[float] = []
    late: list[float] = []
    state = {"wall0": None, "t0": None}
    rss: list[tuple[float, float]] = []
    every = min(10.0, args.seconds / 4)  # s between RSS readings
    step = eng.step

    def timed_step(t, frames):
        c0 = time.perf_counter()
        if state["wall0"] is None:
            state["wall0"], state["t0"] = c0, t - dt
        out = step(t, frames)
        c1 = time.perf_counter()
        if t - state["t0"] >= args.warmup:
            tick_ms.append((c1 - c0) * 1e3)
            late.append((c1 - state["wall0"]) - (t - state["t0"]))  # s behind the tick's deadline
        if not rss or t - rss[-1][0] >= every:
            rss.append((t, rss_mb()))
        return out

    eng.step = timed_step
    stop = threading.Event()

    def reader():  # the UI's side: a snapshot 20 times a second
        while not stop.is_set():
            snap = loop.snapshot
            if snap is not None:
                _ = (snap.tick.state, snap.tick.tool.tolist(), snap.loop_hz)
            time.sleep(0.05)

    th = threading.Thread(target=reader, daemon=True)
    th.start()
    wall = time.perf_counter()
    loop.run()
    wall = time.perf_counter() - wall
    stop.set()
    th.join()
    if loop.error:
        raise SystemExit(f"the live loop stopped: {loop.error}")
    after = [(t, m) for t, m in rss if t >= args.warmup]
    start, end = after[0][1], after[-1][1]
    late = np.array(late)
    times = np.array(tick_ms)
    return {
        "seconds": args.seconds,
        "ticks": int(len(times)),
        "wall_s": round(wall, 1),
        "rss_start_mb": round(start, 1),
        "rss_end_mb": round(end, 1),
        "rss_max_mb": round(max(m for _, m in after), 1),
        "rss_growth_pct": round(100 * (end - start) / start, 2),
        "tick_p50_ms": round(float(np.percentile(times, 50)), 3),
        "tick_p99_ms": round(float(np.percentile(times, 99)), 3),
        "tick_max_ms": round(float(times.max()), 1),
        "missed_ticks": int((late > dt).sum()),
        "missed_pct": round(100 * float((late > dt).mean()), 3),
        "scripts_done": cycles[0],
    }, args


if __name__ == "__main__":
    figures, args = main()
    print(
        f"{figures['ticks']} ticks in {figures['wall_s']} s: RSS {figures['rss_start_mb']} -> "
        f"{figures['rss_end_mb']} MB ({figures['rss_growth_pct']:+.2f} %), tick p99 {figures['tick_p99_ms']} ms, "
        f"{figures['missed_ticks']} missed ({figures['missed_pct']} %)"
    )
    emit("soak", figures, args, goals={"rss_growth_pct": "<= 5", "missed_pct": "~ 0"})
