"""What a Rerun recording costs a scenario: real-time factor with and without --rerun, file size.

(Named rerun_cost, not rerun: a bench runs with bench/ first on its path, where a rerun.py would
stand in for the rerun package itself. Its result is bench/results/rerun.json.)

Runs the scenario in pairs, one without a recorder and one with, the order changing every
pair, so a load on the machine that comes and goes falls on both alike. The real-time factor is simulated time
over the loop's wall time (what ``gesturefsm run`` prints); the recorder's thread may still
be writing when the loop ends, so the factor with the file closed is given too, and the ratio
on CPU time (every thread's), which a busy machine disturbs less than wall time. The size is
per simulated minute, without the arm's meshes, which every file holds once (given apart).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from benchlib import bench_parser, emit, require

require("rerun")

from gesturefsm import shipped  # noqa: E402
from gesturefsm.runs.runner import make_engine, run  # noqa: E402
from gesturefsm.scenario.spec import load_scenario  # noqa: E402
from gesturefsm.observers.rerun_recording import RerunRecorder, recorder_for  # noqa: E402


def main() -> None:
    """Pairs of runs without and with a recording; the figures as one JSON line."""
    ap = bench_parser(__doc__)
    ap.add_argument("--scenario", default="pick_place")
    ap.add_argument("--pairs", type=int, default=4, help="runs without and with --rerun, alternating")
    args = ap.parse_args()
    name = "button" if args.quick and args.scenario == "pick_place" else args.scenario
    pairs = 1 if args.quick else args.pairs
    sc = load_scenario(shipped.scenario(name))
    out = Path(tempfile.mkdtemp(prefix="bench_rerun_"))

    static = out / "static.rrd"  # the arm's meshes, the scene and the blueprint: no tick
    engine = make_engine(sc)
    RerunRecorder(str(static), "static", engine.behaviour.gestures.names, engine).finish()
    engine.close()
    static_mb = static.stat().st_size / 1e6

    plain, recorded, closed, ratios, cpu_ratios, sizes, cpu_plain, cpu_recorded = ([] for _ in range(8))
    loop_us, thread_us, tick_us, recorders = [], [], [], []
    for k in range(pairs):
        path = out / f"run{k}.rrd"

        def recording(engine, path=path):
            recorders.append(recorder_for(str(path), name)(engine))
            return recorders[-1]

        def timed(observe=None):
            w0, c0 = time.perf_counter(), time.process_time()
            r = run(sc, observe=observe)
            # the wall time with the file opened, the meshes logged and the queue drained; the CPU
            # time of every thread, the recorder's with the loop's
            return r, time.perf_counter() - w0, time.process_time() - c0

        if k % 2:  # the order changes every pair (ABBA): a run does not gain by coming second
            (r1, total, cpu1), (r0, _, cpu0) = timed(recording), timed()
        else:
            (r0, _, cpu0), (r1, total, cpu1) = timed(), timed(recording)
        assert r0.success == r1.success and abs(r0.sim_s - r1.sim_s) < 1e-6, "the recorder changed the run"
        plain.append(r0.sim_s / r0.wall_s)
        recorded.append(r1.sim_s / r1.wall_s)
        closed.append(r1.sim_s / total)
        ratios.append(recorded[-1] / plain[-1])
        cpu_ratios.append(cpu0 / cpu1)
        cpu_plain.append(cpu0)
        ticks = recorders[-1].samples
        loop_us.append(recorders[-1].loop_s / ticks * 1e6)
        thread_us.append(recorders[-1].thread_cpu_s / ticks * 1e6)
        tick_us.append(cpu0 / ticks * 1e6)
        cpu_recorded.append(cpu1)
        sizes.append((path.stat().st_size / 1e6 - static_mb) / (r1.sim_s / 60))
    figures = {
        "scenario": name,
        "pairs": pairs,
        "sim_s_per_run": round(r1.sim_s, 2),
        "rtf_without_x": round(statistics.median(plain), 2),
        "rtf_with_rerun_x": round(statistics.median(recorded), 2),
        "rtf_ratio_median": round(statistics.median(ratios), 3),
        "rtf_ratio_min": round(min(ratios), 3),
        "rtf_with_file_closed_x": round(statistics.median(closed), 2),
        "cpu_rtf_ratio_median": round(statistics.median(cpu_ratios), 3),
        "mb_per_sim_minute": round(statistics.median(sizes), 2),
        "recorder_loop_us_per_tick": round(statistics.median(loop_us), 1),
        "recorder_thread_cpu_us_per_tick": round(statistics.median(thread_us), 1),
        "run_cpu_us_per_tick_without": round(statistics.median(tick_us), 1),
        "rtf_ratio_one_core_bound": round(
            statistics.median(t / (t + a + b) for t, a, b in zip(tick_us, loop_us, thread_us)), 3
        ),
        "rtf_without_each_x": [round(x, 2) for x in plain],
        "rtf_with_rerun_each_x": [round(x, 2) for x in recorded],
        "cpu_s_without_each": [round(x, 2) for x in cpu_plain],
        "cpu_s_with_rerun_each": [round(x, 2) for x in cpu_recorded],
        "static_mb": round(static_mb, 2),
    }
    emit(
        "rerun",
        figures,
        args,
        goals={"rtf_ratio_median": ">= 0.8"},
        notes={
            "rtf_ratio_median": "per pair, the factor with --rerun over the one without, runs alternating",
            "rtf_with_file_closed_x": "wall time from the engine's start to the file closed, the drain included",
            "cpu_rtf_ratio_median": "the same ratio on CPU time (all threads): what the recorder costs where the"
            " loop and the recorder share one core, and steadier than wall time on a loaded machine",
            "static_mb": "the iiwa's URDF meshes (visual and collision), once a file",
            "rtf_ratio_one_core_bound": "a run's CPU a tick over that plus the recorder's (its queueing on the"
            " loop's thread, its own thread's CPU): the ratio were both to share one core, measured per thread,"
            " which the machine's load disturbs least",
        },
    )


if __name__ == "__main__":
    main()
