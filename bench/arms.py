"""Every shipped arm on the three tasks: success over seeded simulated operators, IK time and
error, and the run's real-time factor against the iiwa's, in the same process; an arm that is
not shipped (a UR3 from its description package, a three-line arm file); pick-and-place through
the ROS 2 bridge with ``sim-robot --ros2 --arm panda``.

    python bench/arms.py [--operators N] [--arms iiwa,panda] [--bridge-runs N] [--quick]

Goals: success >= 95% where the arm reaches the task, warm IK p50 <= 2 ms and <= 1 mm, real-time
factor >= 0.8 of the iiwa's. Runs one operator at a time (no contention in the timing). The
last line is JSON.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

from benchlib import bench_parser, emit

from gesturefsm.robot import ikbench
from gesturefsm.robot.armfile import load_arm, shipped_arms
from gesturefsm.robot.armfit import arm_reach, scene_scale
from gesturefsm.runs.study import run_study

ROOT = Path(__file__).resolve().parents[1]
TASKS = ("pick_place", "drawer", "button")


def tasks_of(name: str, operators: int, tasks=TASKS) -> dict:
    """Each task's success over ``operators`` seeded operators on arm ``name``, and the time."""
    out = {}
    for task in tasks:
        r = run_study(str(ROOT / "examples" / f"{task}.yaml"), operators, workers=1, arm=name)
        out[task] = {
            "success_rate": r["success_rate"],
            "task_s_mean": round(r["task_s_mean"], 2) if r["task_s_mean"] else None,
            "sim_s": r["sim_s"],
            "wall_s": r["wall_s"],
            "failed": sorted({c for row in r["operators"] for c in row["failed"]}),  # for the notes
        }
        print(
            f"  {name:8s} {task:10s} success {r['success_rate']:.0%} of {operators}, "
            f"{r['sim_s'] / max(r['wall_s'], 1e-9):.1f}x real time",
            file=sys.stderr,
        )
    return out


def ik_of(name: str, goals: int) -> dict:
    """Warm and cold IK over ``goals`` reachable goals of arm ``name``."""
    r = ikbench.bench_ik(goals, arm=load_arm(name))
    return {
        "warm_p50_ms": r["warm"]["p50_ms"],
        "warm_p99_ms": r["warm"]["p99_ms"],
        "warm_success_rate": r["warm"]["success_rate"],
        "warm_max_pos_err_m": r["warm"]["max_pos_err_m"],
        "cold_p50_ms": r["cold"]["p50_ms"],
        "cold_success_rate": r["cold"]["success_rate"],
    }


def unshipped_ur3(operators: int) -> dict:
    """pick_place with a UR3 from example-robot-data's ur_description, copied as a user's own
    package, and an arm file of three lines (as docs/tutorials/your-arm.md does)."""
    import shutil

    robots = Path(
        metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")
    )
    with tempfile.TemporaryDirectory() as tmp:
        pkg = Path(tmp) / "ur_description"
        (pkg / "urdf").mkdir(parents=True)
        shutil.copytree(robots / "ur_description/meshes/ur3", pkg / "meshes/ur3")
        text = (robots / "ur_description/urdf/ur3_robot.urdf").read_text()
        (pkg / "urdf/ur3_robot.urdf").write_text(
            text.replace("package://example-robot-data/robots/ur_description/", "package://ur_description/")
        )
        arm = Path(tmp) / "my_ur3.yaml"
        arm.write_text("urdf: ur_description/urdf/ur3_robot.urdf\nend_effector: tool0\ntool: suction\n")
        r = run_study(str(ROOT / "examples" / "pick_place.yaml"), operators, workers=1, arm=str(arm))
        return {
            "arm_file_lines": 3,
            "reach_m": round(arm_reach(load_arm(str(arm))), 3),
            "pick_place_success_rate": r["success_rate"],
            "operators": operators,
        }


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def bridged_panda(runs: int) -> dict:
    """pick_place through the ROS 2 bridge: ``sim-robot --ros2 --arm panda`` in its own process,
    the ``ros2`` backend told the far side is a Panda; ``runs`` seeded operators, on the wall clock.
    Returns the figures and the criteria that failed."""
    from gesturefsm.robot.robotspec import RobotSpec
    from gesturefsm.runs.runner import run
    from gesturefsm.scenario.spec import load_scenario

    port = _free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    log = tempfile.NamedTemporaryFile("w", suffix=".log", delete=False)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gesturefsm.cli",
            "sim-robot",
            "--ros2",
            "--arm",
            "panda",
            "--endpoint",
            endpoint,
            "--scene",
            str(ROOT / "scenes" / "pick_place.yaml"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=log,
    )
    try:
        deadline = time.monotonic() + 120
        while "sim-robot: listening" not in Path(log.name).read_text():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"sim-robot did not start: {Path(log.name).read_text()[-2000:]}")
            time.sleep(0.2)
        ok, failed = 0, set()
        for seed in range(runs):
            sc = load_scenario(ROOT / "examples" / "pick_place.yaml", "panda")
            r = run(
                sc, seed=seed, robot=RobotSpec("ros2", {"endpoint": endpoint, "connect_timeout_s": 60.0}, arm="panda")
            )
            ok += r.success
            failed |= {o.criterion for o in r.criteria if not o.ok}
            print(f"  ros2 panda pick_place seed {seed}: {'PASS' if r.success else 'FAIL'}", file=sys.stderr)
        return {"runs": runs, "success_rate": ok / runs}, sorted(failed)
    finally:
        proc.terminate()
        proc.wait(60)


def main() -> None:
    ap = bench_parser(__doc__)
    ap.add_argument("--operators", type=int, default=20)
    ap.add_argument("--arms", help="comma-separated arm names (default: every shipped arm installed)")
    ap.add_argument("--ik-goals", type=int, default=200)
    ap.add_argument("--bridge-runs", type=int, default=3)
    args = ap.parse_args()
    tasks = TASKS
    registry = shipped_arms()
    names = args.arms.split(",") if args.arms else [n for n in registry if registry.get(n).available]
    if args.quick:  # checks the bench runs: two arms, one task, one operator
        args.operators, args.ik_goals, args.bridge_runs = 1, 10, 0
        names, tasks = ["iiwa", "panda"], TASKS[:1]
    if "iiwa" not in names:
        names.insert(0, "iiwa")  # the reference of the real-time factor
    skipped = sorted(n for n in registry if not registry.get(n).available)
    figures: dict = {"operators": args.operators, "arms": {}}
    goals: dict = {}
    notes: dict = {}
    failures: dict = {}
    for name in names:
        model = load_arm(name)
        print(f"{name}: reach {arm_reach(model):.2f} m, scene scale {scene_scale(model):.3f}", file=sys.stderr)
        done = tasks_of(name, args.operators, tasks)
        sim = sum(t["sim_s"] for t in done.values())
        wall = sum(t["wall_s"] for t in done.values())
        row = {
            "joints": len(model.joint_names),
            "reach_m": round(arm_reach(model), 3),
            "scene_scale": round(scene_scale(model), 4),
        }
        for task, t in done.items():
            row[f"{task}_success_rate"] = t["success_rate"]
            row[f"{task}_task_s_mean"] = t["task_s_mean"]
            failures[(name, task)] = t["failed"]
        row["realtime_factor"] = round(sim / max(wall, 1e-9), 2)
        row.update({f"ik_{k}": v for k, v in ik_of(name, args.ik_goals).items()})
        figures["arms"][name] = row
    base = figures["arms"]["iiwa"]["realtime_factor"]
    for name, row in figures["arms"].items():
        row["realtime_factor_vs_iiwa"] = round(row["realtime_factor"] / base, 3)
        for task in tasks:
            key = f"arms.{name}.{task}_success_rate"
            goals[key] = ">= 0.95"
            if row[f"{task}_success_rate"] < 0.95 and failures[(name, task)]:
                notes[key] = "failed: " + ", ".join(failures[(name, task)])
        goals[f"arms.{name}.ik_warm_p50_ms"] = "<= 2"
        goals[f"arms.{name}.ik_warm_max_pos_err_m"] = "<= 0.001"
        goals[f"arms.{name}.realtime_factor_vs_iiwa"] = ">= 0.8"
    if not args.quick and ("ur5" in names or "so101" in names):  # the arms extra is there: a UR3 of one's own
        figures["unshipped_ur3"] = unshipped_ur3(args.operators)
        goals["unshipped_ur3.pick_place_success_rate"] = ">= 0.95"
    if args.bridge_runs:
        try:
            import zenoh  # noqa: F401
        except ImportError:
            notes["ros2_panda"] = "not measured: the ros2 extra is not installed"
        else:
            figures["ros2_panda"], failed = bridged_panda(args.bridge_runs)
            goals["ros2_panda.success_rate"] = ">= 1.0"
            if failed:
                notes["ros2_panda.success_rate"] = "failed: " + ", ".join(failed)
    if skipped:
        notes["arms"] = "not measured (their extra is not installed): " + ", ".join(skipped)
    emit("arms", figures, args, goals=goals, notes=notes)


if __name__ == "__main__":
    main()
