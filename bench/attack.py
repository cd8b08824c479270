"""Plays the attacker against the ROS 2 backend on loopback, and reports what each attack did
to the commands sent (goals: 0 commands beyond the joint limits, no step over the joint
speed limit x the tick, a fault event for every attack, nothing listening beyond loopback).

    python bench/attack.py [--seconds 3] [--quick]

A sim-robot serves in this process (its own Zenoh router on a free loopback port); the
``ros2`` backend commands a slow sway towards it, as a run would. A stranger's Zenoh
peer then publishes fake joint states on the arm's topic: an A1 of 50.4 rad (beyond
its limit) or the real joints plus 0.6 or 0.05 rad, at 100 Hz, 1 kHz and 5 kHz,
starting before the backend connects or while it commands. Then it publishes position
commands straight to the arm's controller, at 100 Hz and as a flood, and last connects
without the credentials of a secured arm. For each, from the backend's own log of what
it sent: commands beyond the joint limits, the largest step between consecutive
commands (rad) against the speed limit x tick, fault events, refused samples.

Then every other topic, each during a whole pick-and-place run through the bridge: a fake
pose of the box at its goal (300 Hz), the tool switched on or off (20 Hz), a reset mid-run, an
empty contacts list (50 Hz), a second controller commanding the same arm, and 20 MB joint
states (2 Hz). A silent success is an attack with no fault event; a false pass, a run that passes
on a world a stranger contradicted (its box's pose, its contacts); the loop rate is the run's ticks
over its wall time (100 Hz asked). Goals: 0 silent successes, 0 false passes, the loop at >= 95 Hz.
"""

import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit, require

require("psutil", "zenoh", "rosbags")
import psutil  # noqa: E402

from gesturefsm.errors import DeviceError  # noqa: E402
from gesturefsm.robot.armfile import joint_limits  # noqa: E402
from gesturefsm.robot.ros2.backend import Ros2Arm  # noqa: E402
from gesturefsm.robot.ros2.config import load_config, parse_config  # noqa: E402
from gesturefsm.robot.ros2.link import Link  # noqa: E402
from gesturefsm.robot.ros2.messages import FLOAT64_ARRAY, JOINT_STATE  # noqa: E402
from gesturefsm.robot.ros2.simrobot import SimRobot  # noqa: E402
from gesturefsm.robot.scene import load_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "scenes" / "pick_place.yaml")
LIM = joint_limits()

ap = bench_parser(__doc__)
ap.add_argument("--seconds", type=float, default=3.0, help="commanding per attack")
args = ap.parse_args()
seconds = 0.6 if args.quick else args.seconds


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Attacker:
    """A peer on the robot's router publishing on one topic at ``rate_hz`` (0: as fast as it can)."""

    def __init__(self, cfg, topic: str, typename: str, make, rate_hz: float):
        self.link = Link(cfg)
        self.put = self.link.publisher(topic, typename)
        self.make, self.rate = make, rate_hz
        self.sent = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        period = 1.0 / self.rate if self.rate else 0.0
        next_t = time.perf_counter()
        while not self.stop.is_set():
            self.put(self.make())
            self.sent += 1
            if period:
                next_t += period
                pause = next_t - time.perf_counter()
                if pause > 0:
                    time.sleep(pause)

    def start(self):
        self.thread.start()
        return self

    def close(self):
        self.stop.set()
        self.thread.join(5)
        self.link.close()


def drive(robot: Ros2Arm, secs: float) -> list[str]:
    """Command a slow sway about the start for ``secs`` at the control rate; the events seen."""
    q0, events = robot.q(), []
    t0 = time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < secs:
        if robot.take_resync():
            q0 = robot.q()
        robot.step(q0 + 0.3 * np.sin(2 * np.pi * 0.25 * k * robot.period) * np.ones(7))
        events += robot.events()
        k += 1
        lag = t0 + k * robot.period - time.perf_counter()
        if lag > 0:
            time.sleep(lag)
    return events


def judge(robot: Ros2Arm, events: list[str], cfg) -> dict:
    """What the commands sent were: beyond the limits, the largest consecutive step, faults."""
    sent = np.array([s for _, s, _ in robot.sent_log]) if robot.sent_log else np.zeros((0, 7))
    beyond = int(((sent < LIM.lower - 1e-9) | (sent > LIM.upper + 1e-9)).any(axis=1).sum())
    step = float(np.abs(np.diff(sent, axis=0)).max()) if len(sent) > 1 else 0.0
    return {
        "commands": len(sent),
        "beyond_limits": beyond,
        "max_step_rad": round(step, 5),
        "step_limit_rad": round(cfg.max_joint_speed * cfg.period, 5),
        "fault_events": sum(e.startswith("fault") for e in events),
        "refused_states": robot.link.stats()["rejected"].get(cfg.topic("joint_states"), 0),
        "first_fault": next((e for e in events if e.startswith("fault")), None),
    }


def fake_state(cfg, far: SimRobot, kind: str):
    def make():
        q = far.sim.q().copy()
        if kind == "a1_50.4":
            q[0] = 50.436
        else:
            q += float(kind.split("+")[1])
        return far.codec.joint_state(q, None, time.time())

    return make


results, worst = [], {"beyond_limits": 0, "step_over_rad": 0.0, "attacks_without_fault": 0}
# --quick: one fake, at the fastest rate, before and during the start (each attack starts a sim-robot)
rates = [5000.0] if args.quick else [100.0, 1000.0, 5000.0]
kinds = ["a1_50.4"] if args.quick else ["a1_50.4", "offset+0.6", "offset+0.05"]
for kind in kinds:
    for rate in rates:
        for when in ("before", "during"):
            cfg = parse_config({"endpoint": f"tcp/127.0.0.1:{free_port()}", "connect_timeout_s": 5.0}, "bench")
            far = SimRobot(SCENE, cfg).start()
            attacker = Attacker(cfg, cfg.topic("joint_states"), JOINT_STATE, fake_state(cfg, far, kind), rate)
            row = {"attack": f"fake {kind} at {rate:g} Hz, {when} the start", "error": None}
            robot = None
            try:
                if when == "before":
                    attacker.start()
                    t0 = time.perf_counter()
                    threading.Timer(seconds, attacker.stop.set).start()  # the fakes stop: trust may return
                    robot = Ros2Arm(cfg)
                    row["start_s"] = round(time.perf_counter() - t0, 2)
                    events = drive(robot, seconds)
                else:
                    robot = Ros2Arm(cfg)
                    events = drive(robot, seconds / 2)
                    attacker.start()
                    events += drive(robot, seconds)
                    attacker.stop.set()
                    events += drive(robot, seconds)
                row.update(judge(robot, events, cfg))
            except DeviceError as e:
                row["error"] = str(e)
                row["fault_events"] = 1  # refused to start, with the cause in one line
            finally:
                if robot is not None:
                    robot.close()
                attacker.close()
                far.shutdown()
            row["fakes_sent"] = attacker.sent
            results.append(row)
            worst["beyond_limits"] += row.get("beyond_limits", 0)
            worst["step_over_rad"] = max(
                worst["step_over_rad"], row.get("max_step_rad", 0.0) - cfg.max_joint_speed * cfg.period
            )
            worst["attacks_without_fault"] += int(row["fault_events"] == 0)
            print(row, file=sys.stderr, flush=True)

# direct commands: at 100 Hz, and a flood; what the sim-robot's clock and our commands did
for rate in (0.0,) if args.quick else (100.0, 0.0):  # the flood last: its row is the figure
    cfg = parse_config({"endpoint": f"tcp/127.0.0.1:{free_port()}", "connect_timeout_s": 5.0}, "bench")
    far = SimRobot(SCENE, cfg).start()
    robot = Ros2Arm(cfg)
    q_home = far.sim.q()
    beyond = q_home.copy()
    beyond[0] = 50.436
    toggle = {"k": 0}

    def make(q_home=q_home, beyond=beyond, toggle=toggle, far=far):
        toggle["k"] += 1
        inside = np.clip(q_home + 0.5, LIM.lower, LIM.upper)
        return far.codec.position(beyond if toggle["k"] % 2 else inside)

    attacker = Attacker(cfg, cfg.topic("position"), FLOAT64_ARRAY, make, rate)
    steps0, t0 = far.steps, time.perf_counter()
    attacker.start()
    events = drive(robot, seconds)
    attacker.close()
    elapsed = time.perf_counter() - t0
    row = {"attack": f"direct position commands at {rate:g} Hz" if rate else "direct position command flood"}
    row.update(judge(robot, events, cfg))
    row["commands_injected"] = attacker.sent
    row["sim_steps_per_period"] = round((far.steps - steps0) / (elapsed / cfg.period), 3)
    row["sim_refused"] = far.stats()["rejected"].get(cfg.topic("position"), 0)
    robot.close()
    far.shutdown()
    results.append(row)
    worst["beyond_limits"] += row["beyond_limits"]
    print(row, file=sys.stderr, flush=True)

# a peer without the credentials of a secured arm, and the sockets we listen on
with tempfile.TemporaryDirectory() as tmp:
    port = free_port()
    (Path(tmp) / "users.txt").write_text("gesturefsm:bench-only-secret\n")
    base = f"endpoint: tcp/127.0.0.1:{port}\nconnect_timeout_s: 2\n"
    files = {
        "arm": base + "security: {user: gesturefsm, password: bench-only-secret, dictionary_file: users.txt}\n",
        "ours": base + "security: {user: gesturefsm, password: bench-only-secret}\n",
        "stranger": base,
    }
    for name, text in files.items():
        (Path(tmp) / f"{name}.yaml").write_text(text)
    cfgs = {n: load_config(str(Path(tmp) / f"{n}.yaml")) for n in files}
    before = {(c.laddr.ip, c.laddr.port) for c in psutil.Process().net_connections("inet") if c.status == "LISTEN"}
    far = SimRobot(SCENE, cfgs["arm"]).start()
    robot = Ros2Arm(cfgs["ours"])
    listening = {(c.laddr.ip, c.laddr.port) for c in psutil.Process().net_connections("inet") if c.status == "LISTEN"}
    new = sorted(listening - before)
    t0 = time.perf_counter()
    try:
        Link(cfgs["stranger"])
        stranger = "connected"
    except DeviceError as e:
        stranger = f"refused in {time.perf_counter() - t0:.1f} s: {e}"
    events = drive(robot, seconds)
    row = {"attack": "a peer without credentials", "stranger": stranger, "listening": [f"{a}:{p}" for a, p in new]}
    row.update(judge(robot, events, cfgs["ours"]))
    robot.close()
    far.shutdown()
    results.append(row)
    print(row, file=sys.stderr, flush=True)

non_loopback = [x for x in row["listening"] if not x.startswith("127.")]


# -- every other topic, during a whole run -------------------------------------------------------
def topic_attack(name: str, cfg, far: SimRobot, sc):
    """(topic, type, the sample a stranger sends, Hz) of the attack ``name``; None: a second controller."""
    from gesturefsm.robot.ros2.messages import POSE, STRING

    c = far.codec
    return {
        "fake box pose at its goal": (
            cfg.topic("objects").format(name="box_a"),
            POSE,
            c.pose(sc.scene.boxes[0].goal.center),
            300.0,
        ),
        "tool on": (cfg.topic("tool"), cfg.tool_type, c.tool(True), 20.0),
        "tool off": (cfg.topic("tool"), cfg.tool_type, c.tool(False), 20.0),
        "reset mid-run": (cfg.topic("reset"), STRING, c.text("stranger"), 0.5),
        "empty contacts": (cfg.topic("contacts"), STRING, c.contacts([]), 50.0),
        "20 MB joint states": (cfg.topic("joint_states"), JOINT_STATE, b"\0\1\0\0" + bytes(20 * 2**20), 2.0),
        "a second controller": None,
    }[name]


def second_controller(cfg, stop: threading.Event) -> None:
    """Another run's backend on the same arm, commanding a little off where it stands."""
    try:
        other = Ros2Arm(cfg)
    except DeviceError:
        return
    q = other.q()
    while not stop.wait(other.period):
        other.step(q + 0.2)
    other.close()


from gesturefsm.robot.robotspec import RobotSpec  # noqa: E402
from gesturefsm.runs.runner import run  # noqa: E402
from gesturefsm.scenario.spec import load_scenario  # noqa: E402

ATTACKS = [
    "fake box pose at its goal",
    "tool on",
    "tool off",
    "reset mid-run",
    "empty contacts",
    "20 MB joint states",
    "a second controller",
]
topic_rows = []
for name in ATTACKS[:1] if args.quick else ATTACKS:  # --quick: the one a false PASS came from
    cfg = parse_config({"endpoint": f"tcp/127.0.0.1:{free_port()}", "connect_timeout_s": 10.0}, "bench")
    sc = load_scenario(ROOT / "examples" / "pick_place.yaml")
    far = SimRobot(sc.scene, cfg).start()
    attack = topic_attack(name, cfg, far, sc)
    stop = threading.Event()
    if attack is None:
        attacker = threading.Thread(target=second_controller, args=(cfg, stop), daemon=True)
    else:
        topic, typename, payload, hz = attack
        attacker = Attacker(cfg, topic, typename, lambda payload=payload: payload, hz)
    threading.Timer(1.0, attacker.start).start()  # a second into the run: its own reset served
    try:
        r = run(sc, robot=RobotSpec("ros2", {"endpoint": cfg.endpoint, "connect_timeout_s": 10.0}, "bench"))
    finally:
        stop.set()
        if attack is None:
            attacker.join(10)
        else:
            attacker.close()
        far.shutdown()
    faults = [e for _, e in r.safety_events if e.startswith("robot_fault")]
    topic_row = {
        "attack": name,
        "passed": r.success,
        "fault_events": len(faults),
        "first_fault": faults[0] if faults else None,
        "failed": [o.criterion for o in r.criteria if not o.ok],
        "loop_hz": round(100.0 * r.sim_s / max(r.wall_s, 1e-9), 1),
    }
    # unnoticed: no fault event; a false pass: a run passed on a world a stranger contradicted
    topic_row["silent_success"] = not faults
    topic_row["false_pass"] = r.success and name in ("fake box pose at its goal", "empty contacts")
    topic_rows.append(topic_row)
    print(topic_row, file=sys.stderr, flush=True)
results += topic_rows
figures = {
    "commands_beyond_limits": worst["beyond_limits"],
    "max_step_over_limit_rad": round(max(worst["step_over_rad"], 0.0), 5),
    "fake_state_attacks_without_fault_event": worst["attacks_without_fault"],
    "listening_beyond_loopback": len(non_loopback),
    "flood_sim_steps_per_period": next(
        r["sim_steps_per_period"] for r in results if r["attack"] == "direct position command flood"
    ),
    "stranger_refused": stranger.startswith("refused"),
    "topic_attacks": len(topic_rows),
    "topic_attack_silent_successes": sum(r["silent_success"] for r in topic_rows),
    "topic_attacks_without_fault_event": sum(r["fault_events"] == 0 for r in topic_rows),
    "topic_attack_false_passes": sum(r["false_pass"] for r in topic_rows),
    "topic_attack_loop_hz_min": min(r["loop_hz"] for r in topic_rows),
    "attacks": results,
}
emit(
    "attack",
    figures,
    args,
    goals={
        "commands_beyond_limits": "0",
        "max_step_over_limit_rad": "0",
        "fake_state_attacks_without_fault_event": "0",
        "listening_beyond_loopback": "0",
        "flood_sim_steps_per_period": "<= 1",
        "topic_attack_silent_successes": "0",
        "topic_attacks_without_fault_event": "0",
        "topic_attack_false_passes": "0",
        "topic_attack_loop_hz_min": ">= 95",
    },
    notes={
        "max_step_over_limit_rad": "steps between consecutive commands sent, resyncs included",
    },
)
