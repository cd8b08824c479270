"""The ROS 2 bridge on loopback: command-to-joint-state round trip and the command rate
held while a scenario runs through it (goals: p99 <= 5 ms, 100 Hz).

    python bench/ros2.py [--scenario examples/pick_place.yaml] [--runs 1] [--style position] [--bare 1000]

Starts ``gesturefsm sim-robot --ros2`` in its own process on a free loopback port
(no multicast scouting). First the bridge alone: ``--bare`` commands at 100 Hz, and
for each the time from its publication to the first joint state received after it
(sim-robot steps its physics when a command arrives in time for its clock and
publishes the state at once): ``p50_ms``, ``p99_ms``. Then the scenario through the ``ros2`` backend at real
time: the command rate it held (``rate_hz``), the spacing of the commands, and the
same round trip with recognition, the machine and IK sharing the process (and its
GIL) with the Zenoh callbacks. ``--quick``: 20 bare commands, no scenario.
"""

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit, require

require("zenoh", "rosbags")

from gesturefsm.machine.drive import drive  # noqa: E402
from gesturefsm.robot.robot import open_robot  # noqa: E402
from gesturefsm.robot.robotspec import RobotSpec  # noqa: E402
from gesturefsm.scenario.criteria import Watch  # noqa: E402
from gesturefsm.pipeline import PipelineSpec, build  # noqa: E402
from gesturefsm.scenario.spec import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

ap = bench_parser(__doc__)
ap.add_argument("--scenario", default="examples/pick_place.yaml")
ap.add_argument("--runs", type=int, default=1)
ap.add_argument("--style", default="position", choices=["position", "trajectory", "twist"])
ap.add_argument("--bare", type=int, default=1000, help="commands of the bridge-alone phase")
args = ap.parse_args()
if args.quick:
    args.bare, args.runs = 20, 1


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def sim_robot(ep: str, cfg_path: Path, scene: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gesturefsm.cli",
            "sim-robot",
            "--ros2",
            "--scene",
            scene,
            "--endpoint",
            ep,
            "--config",
            str(cfg_path),
        ],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def pct(a, q) -> float:
    return round(float(np.percentile(a, q)), 3)


sc = load_scenario(ROOT / args.scenario)
cfg_path = Path(f"/tmp/gesturefsm_bench_ros2_{os.getpid()}.yaml")
cfg_path.write_text(f"command: {args.style}\n")
spec = lambda ep: RobotSpec("ros2", {"endpoint": ep, "command": args.style, "connect_timeout_s": 120.0}, "b")  # noqa
bare, loaded, gaps, rates, n_cmd, refused, passed, failed = [], [], [], [], 0, 0, [], []
for run in range(args.runs):
    ep = f"tcp/127.0.0.1:{free_port()}"
    far = sim_robot(ep, cfg_path, str(sc.scene.path))
    try:
        # 1. the bridge alone: a command each period, a small sway about the start, nothing else running here
        robot = open_robot(spec(ep), sc.scene).arm
        q0 = robot.q()
        t0 = time.perf_counter()
        for k in range(args.bare):
            robot.step(q0 + 0.05 * np.sin(2 * np.pi * 0.5 * k * robot.period) * np.ones(7))
            lag = t0 + (k + 1) * robot.period - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
        time.sleep(0.05)
        bare += list(robot.round_trips)
        robot.close()
        if args.quick:
            continue

        # 2. the scenario through it, at real time: recognition, the machine, IK in the same process
        pipe = build(PipelineSpec(scenario=sc, robot=spec(ep)))
        engine, operator, frames_until, finished = pipe.engine, pipe.operator, pipe.frames_until, pipe.finished
        robot = engine.arm
        watch = Watch(engine)
        engine.observers.append(watch)
        done = {"for": 0.0}

        def stop(tick, done=done, robot=robot, finished=finished) -> bool:
            done["for"] = done["for"] + robot.period if finished() else 0.0
            return done["for"] >= 1.0

        last = drive(engine, frames_until, sc.time_limit, operator, stop, realtime=True)
        outcomes = [c.evaluate(engine, watch, last.t) for c in sc.criteria]
        passed.append(all(o.ok for o in outcomes))
        failed += [o.as_dict() for o in outcomes if not o.ok]
        times = np.array([t for t, _, _ in robot.sent_log])
        loaded += list(robot.round_trips)
        gaps += np.diff(times).tolist()
        rates.append((len(times) - 1) / (times[-1] - times[0]))
        n_cmd += len(times)
        refused += sum(robot.stats()["rejected"].values())
        engine.close()
    finally:
        far.terminate()
        far.wait(60)
cfg_path.unlink(missing_ok=True)

bare_ms, loaded_ms, gap_ms = (np.array(x) * 1e3 for x in (bare, loaded, gaps))


def pct_or_none(a, q):
    return pct(a, q) if len(a) else None


figures = {
    "style": args.style,
    "scenario": args.scenario,
    "runs": args.runs,
    "p50_ms": pct(bare_ms, 50),
    "p99_ms": pct(bare_ms, 99),
    "bare_commands": len(bare_ms),
    "rate_hz": round(float(np.mean(rates)), 2) if rates else None,
    "scenario_commands": n_cmd,
    "scenario_p50_ms": pct_or_none(loaded_ms, 50),
    "scenario_p99_ms": pct_or_none(loaded_ms, 99),
    "gap_p50_ms": pct_or_none(gap_ms, 50),
    "gap_p99_ms": pct_or_none(gap_ms, 99),
    "gaps_over_15ms": int((gap_ms > 15).sum()),
    "scenario_passed": sum(passed),
    "failed_criteria": failed[:5],
    "refused": refused,
    "load_avg_1m": round(os.getloadavg()[0], 2),
}
print(
    f"bare loopback round trip (command out -> joint state back): p50 {figures['p50_ms']:.2f} ms, "
    f"p99 {figures['p99_ms']:.2f} ms over {len(bare_ms)} commands",
    file=sys.stderr,
)
if rates:
    print(
        f"under {args.scenario}: rate {figures['rate_hz']:.1f} Hz over {n_cmd} commands (gap p50 "
        f"{figures['gap_p50_ms']:.1f} ms, p99 {figures['gap_p99_ms']:.1f} ms, {figures['gaps_over_15ms']} over 15 ms); "
        f"round trip p50 {figures['scenario_p50_ms']:.2f} ms, p99 {figures['scenario_p99_ms']:.2f} ms; "
        f"passed {sum(passed)} of {len(passed)} run(s)",
        file=sys.stderr,
    )
emit(
    "ros2",
    figures,
    args,
    goals={"p99_ms": "<= 5", "rate_hz": ">= 99"},
    notes={"p50_ms": "sim-robot steps on its own clock: a command waits for its step at most one period"},
)
