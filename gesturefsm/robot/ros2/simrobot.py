"""``gesturefsm sim-robot --ros2``: our pybullet arm (the configuration's) as a robot that speaks ROS 2 over Zenoh.

It listens on the configured endpoint (where a robot computer's
zenoh-bridge-ros2dds would), takes commands in all three styles and the tool on
their configured topics, and publishes ``JointState``, each scene object's
``PoseStamped`` and the contacts. Its physics runs on its own clock: one step a
control period, however many commands arrive (a flood of them only replaces the
newest target). A command arriving when a step is due is stepped at once, on the
thread that received it, and the state published (as a ros2_control loop applies
the newest command at its next update); otherwise the loop steps on schedule, so
the world goes on and the state keeps coming. Malformed or wrongly-typed commands,
and positions beyond the joint limits, are counted and never applied. A reset
request (``topics.reset``, sent by the ``ros2`` backend as a run starts) puts the arm
home and every object back where the scene has it, then answers on ``<reset>/done``.

One controller at a time: commands, the tool and resets are taken from the first Zenoh session
that sends them, until it has been quiet :data:`CONTROLLER_HANDOVER_S` (the next run); another
one's meanwhile are refused, counted and named in the stats (``second_controllers``).
"""

from __future__ import annotations

import signal
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.robot.ros2.world import object_topics
from gesturefsm.robot.ros2.config import Ros2Config
from gesturefsm.robot.ros2.link import Link
from gesturefsm.robot.ros2.messages import FLOAT64_ARRAY, JOINT_STATE, POSE, STRING, TRAJECTORY, TWIST, BadMessage
from gesturefsm.robot.ros2.trust import OneSender
from gesturefsm.robot.scene import Drawer, Scene

CONTROLLER_HANDOVER_S = 1.0  # a controller quiet this long may be followed by another (the next run)
TWIST_TIMEOUT_S = 0.1  # a twist older than this is no longer applied (MoveIt Servo's timeout, shortened)


@dataclass
class Received:
    """The newest command of each kind (written by Zenoh threads, read by the loop)."""

    target: np.ndarray | None = None
    twist: tuple[np.ndarray, np.ndarray, float] | None = None  # linear, angular (base frame, SI), time
    tool: bool | None = None
    reset: str | None = None  # the nonce of a reset request not yet served
    log: list = field(default_factory=list)  # (style, decoded value) when recording


class SimRobot:
    """The simulation behind the bridge; :meth:`run` serves until :meth:`stop`."""

    def __init__(self, scene: Scene, cfg: Ros2Config, gui: bool = False, record: bool = False):
        from gesturefsm.robot.ik import IKSolver
        from gesturefsm.robot.sim import Simulation

        self.scene, self.cfg = scene, cfg
        self.sim = Simulation(scene, gui=gui, dt=cfg.period, arm=cfg.model)
        self.ik = IKSolver(self.sim.model)
        self.link = Link(cfg, listen=True)
        self.codec = self.link.codec
        self.rx = Received()
        # one controller at a time: the first one's commands, until it has been quiet a while
        self._controller = OneSender(CONTROLLER_HANDOVER_S)
        self.second_controllers: set[str] = set()  # the sessions refused as a second controller
        self.record = record
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._step_lock = threading.Lock()  # pybullet is stepped by the loop and by command arrivals
        self._serving = False
        self.steps = 0
        self.target = self.sim.q()
        self._t0 = time.monotonic()  # the physics clock's origin: step k is due at t0 + k periods
        self.limits = self.sim.model.limits
        c, t = self.codec, cfg.topic
        if t("position"):
            self.link.subscribe(
                t("position"), FLOAT64_ARRAY, c.read_position, lambda q, who: self._take("position", q, who), True
            )
        if t("trajectory"):
            self.link.subscribe(
                t("trajectory"), TRAJECTORY, c.read_trajectory, lambda v, who: self._take("trajectory", v, who), True
            )
        if t("twist"):
            self.link.subscribe(t("twist"), TWIST, c.read_twist, lambda v, who: self._take("twist", v, who), True)
        if t("tool"):
            self.link.subscribe(t("tool"), cfg.tool_type, c.read_tool, lambda v, who: self._take("tool", v, who), True)
        if t("reset"):
            self.link.subscribe(t("reset"), STRING, c.read_text, lambda v, who: self._take("reset", v, who), True)
            self._pub_reset = self.link.publisher(t("reset") + "/done", STRING, must_arrive=True)
        self._pub_state = self.link.publisher(t("joint_states"), JOINT_STATE)
        self._pub_contacts = self.link.publisher(t("contacts"), STRING) if t("contacts") else None
        self._pub_objects = {
            topic: (self.link.publisher(topic, POSE), spec)
            for topic, spec in (object_topics(scene, cfg).items() if t("objects") else [])
        }

    def _within_limits(self, q: np.ndarray, what: str) -> None:
        """Refuse (:class:`BadMessage`) joints beyond the arm's limits: never clamped, never applied."""
        lim = self.limits
        out = (q < lim.lower) | (q > lim.upper)
        if out.any():
            j = int(np.argmax(out))
            raise BadMessage(
                f"{what}: {self.cfg.joints[j]} = {q[j]:.3f} rad, beyond its limits [{lim.lower[j]:.3f}, {lim.upper[j]:.3f}]"
            )

    def _due(self, now: float) -> bool:
        """True when the physics clock allows a step now: at most one step ahead of the wall
        clock, however many commands arrive (their jitter needs the one)."""
        return self.steps < (now - self._t0) / self.cfg.period + 1

    def _take(self, style: str, value, who: str | None = None) -> None:
        with self._lock:
            second = self._controller.offer(who, time.monotonic())
            if second:
                self.second_controllers.add(who or "unnamed")
        if second:  # one controller per arm: the first, until it has gone quiet
            raise BadMessage(f"{style} from a second controller: {second}")
        if style == "position":
            self._within_limits(value, "Float64MultiArray")
        elif style == "trajectory":
            self._within_limits(value[0], "JointTrajectory")
        with self._lock:
            if style == "reset":
                self.rx.reset = value  # served by the next step, never logged as a command
                return
            if self.record:
                self.rx.log.append((style, value))
            if style == "position":
                self.rx.target = value
            elif style == "trajectory":
                self.rx.target = value[0]
            elif style == "twist":
                lin, ang = value.linear, value.angular
                if self.cfg.twist_units == "unitless":
                    lin, ang = lin * self.cfg.twist_scale[0], ang * self.cfg.twist_scale[1]
                self.rx.twist = (lin, ang, time.monotonic())
            else:
                self.rx.tool = value
        if style != "tool":
            # step here, on the arrival thread, when a step is due: no hand-over to the loop
            # between command and state, and never more steps than the clock allows
            with self._step_lock:
                if not self._serving or not self._due(time.monotonic()):
                    return
                self.step()
            self._wake.set()

    def stats(self) -> dict:
        """The link's sample counts plus the number of physics steps served."""
        return {**self.link.stats(), "steps": self.steps, "second_controllers": sorted(self.second_controllers)}

    def step(self) -> None:
        """Apply the newest commands, advance the physics one period, publish what it sees."""
        with self._lock:
            target, self.rx.target = self.rx.target, None
            twist = self.rx.twist
            tool, self.rx.tool = self.rx.tool, None
            reset, self.rx.reset = self.rx.reset, None
        if reset is not None:
            self.sim.reset()  # the arm home, the objects back, the tool off: as a sim run starts
            self.target = self.sim.q()
            self.rx.twist = None
            self._pub_reset(self.codec.text(reset))
            target = twist = tool = None
        if tool is True:
            self.sim.attach()
        elif tool is False:
            self.sim.release()
        if target is not None:
            self.target = target
        elif twist is not None and time.monotonic() - twist[2] <= TWIST_TIMEOUT_S:
            self.target = self._integrate(twist[0], twist[1])
        self.sim.step(self.target)
        self.steps += 1
        self.publish()

    def _integrate(self, lin: np.ndarray, ang: np.ndarray) -> np.ndarray:
        """Joints after one period of a tool twist (damped least squares, as MoveIt Servo does)."""
        J, _ = self.ik.jacobian(self.target)
        J = J[0]
        v = np.concatenate([lin, ang])
        qd = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), v)
        return self.target + qd * self.cfg.period

    def publish(self) -> None:
        """Publish the joint state, the objects' poses and (when on) the contacts, stamped now."""
        now = time.time()
        self._pub_state(self.codec.joint_state(self.sim.q(), self.sim.qd(), now))
        for pub, (name, obj, k) in self._pub_objects.values():
            pub(self.codec.pose(*self._object_pose(name, obj, k), stamp=now))
        if self._pub_contacts:
            self._pub_contacts(self.codec.contacts(self.sim.contacts()))

    def _object_pose(self, name: str, obj, k: int | None) -> tuple[np.ndarray, np.ndarray]:
        s = self.sim
        if isinstance(obj, Drawer):
            return obj.handle_point(k, s.socket_opening(name, k)), np.array([0, 0, 0, 1.0])
        if k is None and name in s.buttons:
            return obj.action_point + np.array([0, 0, s.button_position(name)]), np.array([0, 0, 0, 1.0])
        pos, orn = s.p.getBasePositionAndOrientation(s.bodies[name], physicsClientId=s.cid)
        return np.array(pos), np.array(orn)

    def run(self, seconds: float | None = None, ready=None) -> None:
        """Serve: a step on each command, or one a period without; until :meth:`stop` (or ``seconds``)."""
        period = self.cfg.period
        end = None if seconds is None else time.monotonic() + seconds
        with self._step_lock:
            self.publish()
            self._t0, self.steps = time.monotonic(), 0
        self._serving = True
        if ready is not None:
            ready()
        while not self._stop.is_set() and (end is None or time.monotonic() < end):
            # a command that arrives in time steps the world itself; one that came early waits
            # here until the clock allows it; without any, the world goes on a period behind
            with self._lock:
                pending = self.rx.target is not None or self.rx.reset is not None
            due = self._t0 + (self.steps - 1 if pending else self.steps + 1) * period
            self._wake.wait(max(0.0, due - time.monotonic()))
            self._wake.clear()
            with self._step_lock:
                now = time.monotonic()
                with self._lock:
                    pending = self.rx.target is not None or self.rx.reset is not None
                behind = self.steps <= (now - self._t0) / period - 1
                if (pending and self._due(now)) or behind:
                    self.step()
                if self.steps < (now - self._t0) / period - 2:
                    # far behind (the process was starved): skip the lost time, never catch up in a burst
                    self._t0 = now - (self.steps + 1) * period
        self._serving = False

    def start(self) -> "SimRobot":
        """Serve in a background thread (tests and benches); :meth:`shutdown` ends it."""
        self._thread = threading.Thread(target=self.run, daemon=True)
        self._thread.start()
        return self

    def shutdown(self) -> None:
        """End :meth:`start`'s serving and close."""
        self.stop()
        self._thread.join(10)
        self.close()

    def stop(self) -> None:
        """Ask :meth:`run` to return."""
        self._stop.set()
        self._wake.set()

    def close(self) -> None:
        """Stop serving, close the Zenoh link, then the simulation."""
        with self._step_lock:
            self._serving = False
        self.link.close()
        with self._step_lock:
            self.sim.close()


def serve(scene: Scene, cfg: Ros2Config, gui: bool = False, seconds: float | None = None, say=print) -> dict:
    """Run a sim-robot until SIGINT/SIGTERM (or ``seconds``); returns its counts."""
    robot = SimRobot(scene, cfg, gui=gui)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: robot.stop())
    try:
        robot.run(
            seconds,
            ready=lambda: say(
                f"sim-robot: listening on {cfg.endpoint} ({cfg.keys} keys), joint states on "
                f"{robot.codec.key(cfg.topic('joint_states'), JOINT_STATE)}, commands on "
                f"{cfg.topic(cfg.command)} ({cfg.command})"
            ),
        )
        return robot.stats()
    finally:
        robot.close()
