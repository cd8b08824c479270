"""The ``ros2`` robot backend: a ROS 2 arm reached over Zenoh (:class:`Ros2Arm`), and the task
world its perception topics report (:class:`~gesturefsm.robot.ros2.world.Ros2World`).

It reads ``sensor_msgs/JointState`` as the arm's state and sends one command a
control period in the configured style. Whatever the arm does, on our side:

- a joint state is a sensor reading, validated (:mod:`~gesturefsm.robot.ros2.trust`):
  one outside the joint limits, or faster than the arm can move, is refused and
  counted, the arm holds, and the stream is believed again only once it has been
  plausible for ``trust_s``; each such episode is a ``robot.fault`` event naming the
  joint and the value;
- no command leaves before the first trusted joint state, and every command after a
  start or a restart begins at the measured joints (the rate limit below is anchored
  there): never a jump;
- every command lies within the joint limits, whatever state came in;
- each command moves every joint by at most ``max_joint_speed`` and the tool by at
  most ``max_tool_speed`` per second, whatever the caller asked;
- while paused (hand lost, e-stop) or while the joint state is stale (older than
  ``stale_s``) nothing new is sent: the position styles repeat the last command
  and the twist style sends zero twists for ``hold_s``, then they go quiet;
- the joint state going stale and coming back are events (``robot.stale``,
  ``robot.recovered``); with no trusted state for ``connect_timeout_s`` the run
  fails with one line (:class:`DeviceError`); after either pause ends, :meth:`take_resync` tells the loop
  to restart its command from the measured joints.

Objects come from ``PoseStamped`` topics when the robot side publishes them
(:mod:`~gesturefsm.robot.ros2.world`); without them the scene's positions stand in for guards
and the world does not observe them, so criteria about them cannot be checked.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import deque

import numpy as np

from gesturefsm.errors import DeviceError
from gesturefsm.robot.arm import STATE_BACK, STATE_FAULT, STATE_STALE
from gesturefsm.robot.robotspec import Backend, RobotSpec
from gesturefsm.robot.robot import Robot
from gesturefsm.robot.ros2.config import RESET_WAIT_S, Ros2Config, parse_config
from gesturefsm.robot.ros2.link import Link
from gesturefsm.robot.ros2.messages import JOINT_STATE, STRING, STYLE_TYPES, BadMessage
from gesturefsm.robot.ros2.trust import OneSender, StateGuard
from gesturefsm.robot.ros2.world import Ros2World
from gesturefsm.robot.scene import Scene


def twist_between(fk, q0: np.ndarray, q1: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The tool twist (base frame, m/s and rad/s) that takes FK(q0) to FK(q1) in ``dt``."""
    from scipy.spatial.transform import Rotation

    T0, T1 = fk(q0), fk(q1)
    lin = (T1[:3, 3] - T0[:3, 3]) / dt
    ang = Rotation.from_matrix(T1[:3, :3] @ T0[:3, :3].T).as_rotvec() / dt
    return lin, ang


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """A rotation matrix's unit quaternion (xyzw, w >= 0), by the largest-diagonal branch
    (scipy's does the same, at twenty times the cost per call, twice a tick)."""
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = np.array([(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4])
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = np.empty(4)
        q[i], q[j], q[k] = s / 4, (R[j, i] + R[i, j]) / s, (R[k, i] + R[i, k]) / s
        q[3] = (R[k, j] - R[j, k]) / s
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


class Ros2Arm:
    """A ROS 2 arm over Zenoh (see the module docstring for what it guarantees)."""

    realtime = True

    def __init__(self, cfg: Ros2Config, clock=time.monotonic):
        from gesturefsm.robot.ik import IKSolver

        self.cfg, self.clock = cfg, clock
        self.model = cfg.model
        self.limits = self.model.limits
        self.guard = StateGuard(cfg.joints, self.limits.lower, self.limits.upper, cfg.max_joint_speed, cfg.trust_s)
        self._fault: str | None = None  # the first fault since the stream was last trusted
        self._fault_told = False  # ... and whether it was an event yet
        self._untrusted_since: float | None = None
        self.link = Link(cfg)
        self.link.report = self.report_fault  # a sample too big to read, once a topic
        self.codec = self.link.codec
        self.ik = IKSolver(self.model)
        self._lock = threading.Lock()
        self._got_state = threading.Event()
        self._q: np.ndarray | None = None
        self._qd: np.ndarray | None = None
        self._rx_t = -math.inf
        self._state_seq = 0
        self._tool_on = False
        self._time = 0.0
        self._paused: str | None = None
        self._stale = False
        self._events: list[str] = []
        self._resync = False  # commands may restart: the loop must restart from q() first
        self._awaiting = False  # ... and until it has, nothing is sent
        self._last_sent: np.ndarray | None = None
        self._hold_left = 0
        self._fk_cache: tuple[bytes, np.ndarray] | None = None
        self._pose_cache: tuple[bytes, np.ndarray, np.ndarray] | None = None
        # s from a command out to the first joint state in after it (the oldest unanswered command's)
        self.round_trips: deque = deque(maxlen=100_000)
        self._pending_t: float | None = None
        self.commands_sent = 0
        # (monotonic time, what was sent: joints, or (linear, angular) in the message's units,
        #  the measured joints then): what robot-echo and the tests compare with the far side
        self.sent_log: deque = deque(maxlen=10_000)

        self._state_from = OneSender()
        self._strangers: set = set()  # (topic, who) of the other controllers already reported
        self.state_key = self.link.subscribe(
            cfg.topic("joint_states"), JOINT_STATE, self.codec.read_joint_state, self._take_state, True
        )
        style = cfg.command
        self._send = self.link.publisher(cfg.topic(style), STYLE_TYPES[style])
        self._send_tool = (
            self.link.publisher(cfg.topic("tool"), cfg.tool_type, must_arrive=True) if cfg.topic("tool") else None
        )
        # what we publish, we also hear: a sample there that is not ours is another controller
        for what in (style, "tool", "reset"):
            topic = cfg.topic(what)
            if topic:
                typename = {"tool": cfg.tool_type, "reset": STRING}.get(what) or STYLE_TYPES[style]
                self.link.subscribe(topic, typename, _unread, lambda _, who, t=topic: self._heard_own(t, who), True)
        if not self._got_state.wait(cfg.connect_timeout_s):
            self.link.close()
            if self.guard.last_fault is not None:
                raise DeviceError(
                    f"no trusted {JOINT_STATE} on {cfg.topic('joint_states')} within {cfg.connect_timeout_s:g} s "
                    f"from {cfg.endpoint}: {self.guard.faults} refused, the last: {self.guard.last_fault}"
                )
            stats = self.link.stats()
            topic = cfg.topic("joint_states")
            refused = stats["rejected"].get(topic, 0)
            if refused:  # they arrive, but do not decode as this arm's: the names, most often
                raise DeviceError(
                    f"no usable {JOINT_STATE} on {topic} within {cfg.connect_timeout_s:g} s from {cfg.endpoint}: "
                    f"{refused} refused, the last: {stats['last_error'].get(topic)} (the configuration's "
                    f"joints: {', '.join(cfg.joints)})"
                )
            raise DeviceError(
                f"no {JOINT_STATE} on {topic} (Zenoh key {self.state_key}) "
                f"within {cfg.connect_timeout_s:g} s from {cfg.endpoint}: is the robot's "
                "zenoh-bridge-ros2dds (or gesturefsm sim-robot --ros2) running?"
            )
        if cfg.topic("reset"):
            self._reset_far_side()
        self._last_sent = self._measured_in_limits()

    def _reset_far_side(self) -> None:
        """Ask a sim-robot to start afresh (arm home, objects back) and wait for its answer; a
        real arm has nobody on the reset topic, and after ``RESET_WAIT_S`` the run goes on."""
        cfg, codec = self.cfg, self.codec
        nonce = os.urandom(8).hex()
        done = threading.Event()

        def answer(text: str) -> None:
            if text == nonce:
                done.set()

        self.link.subscribe(cfg.topic("reset") + "/done", STRING, codec.read_text, answer)
        put = self.link.publisher(cfg.topic("reset"), STRING, must_arrive=True)
        prior = self._fault  # a fault before the reset is still the run's to report
        end = self.clock() + RESET_WAIT_S
        while not done.is_set():
            if self.clock() > end:
                return
            put(codec.text(nonce))  # again until heard: the first may leave before the far side hears us
            done.wait(0.1)
        with self._lock:
            # the arm was put home: a jump a fresh guard must not hold against it
            self.guard = StateGuard(cfg.joints, self.limits.lower, self.limits.upper, cfg.max_joint_speed, cfg.trust_s)
            self._fault = prior
            self._got_state.clear()
        if not self._got_state.wait(cfg.connect_timeout_s):
            self.link.close()
            raise DeviceError(
                f"no trusted {JOINT_STATE} on {cfg.topic('joint_states')} within {cfg.connect_timeout_s:g} s "
                f"after the sim-robot's reset: {self.guard.last_fault or 'none arrived'}"
            )

    # -- what arrives (Zenoh threads) ------------------------------------------------------------
    def report_fault(self, what: str) -> None:
        """Something contradicted the robot or its world (a second publisher, a pose that jumped):
        a ``fault`` event, which the loop makes a ``robot.fault`` trigger and a safety event."""
        with self._lock:
            self._events.append(f"{STATE_FAULT}: {what}")

    def _heard_own(self, topic: str, who: str | None) -> None:
        if who == self.link.zid:
            return
        with self._lock:
            first = (topic, who) not in self._strangers
            self._strangers.add((topic, who))
        if first:
            self.report_fault(f"{topic}: another controller publishes here (its zenoh id: {who or 'none given'})")
        raise BadMessage(f"{topic}: a sample of another controller ({who or 'unnamed'})")

    def _take_state(self, value, who: str | None = None) -> None:
        q, qd = value
        now = self.clock()
        second = self._state_from.offer(who, now)
        if second:
            # while two speak, neither is believed: the first to speak may be the stranger
            with self._lock:
                self.guard.refuse(now, second)
                if self._fault is None:
                    self._fault = second
                first = ("joint_states", who) not in self._strangers
                self._strangers.add(("joint_states", who))
            if first:
                self.report_fault(f"{self.cfg.topic('joint_states')}: {second}")
            raise BadMessage(f"joint state: {second}")
        with self._lock:
            verdict = self.guard.offer(q, now)
            if not verdict.taken:
                if self._fault is None:
                    self._fault = verdict.fault
                raise BadMessage(verdict.fault)  # counted and never taken (Link.subscribe)
            if not self.guard.trusted(now):
                return  # plausible, but not yet believed: the arm stays held
            self._q, self._qd = q, qd
            self._rx_t = now
            self._state_seq += 1
            if self._pending_t is not None:
                self.round_trips.append(now - self._pending_t)
                self._pending_t = None
        self._got_state.set()

    # -- the protocol ---------------------------------------------------------------------------
    @property
    def period(self) -> float:
        """The control period (s): one command sent."""
        return self.cfg.period

    @property
    def time(self) -> float:
        """Seconds of control time since the last reset."""
        return self._time

    @property
    def stale(self) -> bool:
        """True while the arm's joint state is too old to command it."""
        return self._stale

    def state_age(self) -> float:
        """Seconds since the last joint state arrived."""
        with self._lock:
            return self.clock() - self._rx_t

    def reset(self, seed: int | None = None, q: np.ndarray | None = None) -> None:
        """Re-read where the arm is (a real arm is not moved by a reset; ``seed`` has nothing to draw)."""
        if q is not None:
            raise ValueError("a ROS 2 arm cannot be reset to given joints: move it there first")
        self.set_tool(False)
        self._time = 0.0
        self._last_sent = self._measured_in_limits()

    def _measured_in_limits(self) -> np.ndarray:
        """The measured joints within the joint limits: where a command may start (a trusted
        state may lie a margin outside them)."""
        return np.clip(self.q(), self.limits.lower, self.limits.upper)

    def q(self) -> np.ndarray:
        """The last trusted measured joints (rad)."""
        with self._lock:
            return self._q.copy()

    def qd(self) -> np.ndarray:
        """The last measured joint velocities (rad/s); zeros when the state gave none."""
        with self._lock:
            return np.zeros(len(self.cfg.joints)) if self._qd is None else self._qd.copy()

    def _fk(self, q: np.ndarray) -> np.ndarray:
        key = q.tobytes()
        if self._fk_cache is None or self._fk_cache[0] != key:
            self._fk_cache = (key, self.ik.fk(q))
        return self._fk_cache[1]

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """From the measured joints by our kinematics (computed once per joint state)."""
        q = self.q()
        key = q.tobytes()
        if self._pose_cache is None or self._pose_cache[0] != key:
            T = self._fk(q)
            self._pose_cache = (key, T[:3, 3].copy(), quat_xyzw(T[:3, :3]))
        return self._pose_cache[1].copy(), self._pose_cache[2].copy()

    def pause(self, reason: str | None) -> None:
        """Stop commanding the arm (holding it ``hold_s`` first) until called with None, then resync."""
        if reason and not self._paused:
            self._hold_left = int(round(self.cfg.hold_s / self.period))
        elif not reason and self._paused:
            self._resync = self._awaiting = True
        self._paused = reason

    def take_resync(self) -> bool:
        """True once after commands may restart (the caller restarts from :meth:`q`)."""
        if self._resync:
            self._resync = False
            self._awaiting = False
            self._last_sent = self._measured_in_limits()
            return True
        return False

    def events(self) -> list[str]:
        """The robot's own events since the last call (``stale``, ``recovered``, and
        ``fault: <what was wrong>``)."""
        with self._lock:
            out, self._events = self._events, []
        return out

    def step(self, q_target: np.ndarray) -> None:
        """Send one command towards ``q_target`` (within the speed limits), or hold, or nothing."""
        self._time += self.period
        now = self.clock()
        with self._lock:
            trusted = self.guard.trusted(now)
            fault, self._fault = self._fault, None
            age = now - self._rx_t
        fresh = trusted and age <= self.cfg.stale_s
        if fault is not None and not self._fault_told:
            self._fault_told = True
            self._events.append(f"{STATE_FAULT}: {fault}")
        if not fresh and not self._stale:
            self._stale = True
            self._untrusted_since = now
            if fault is None:
                self._events.append(STATE_STALE)
            self._hold_left = int(round(self.cfg.hold_s / self.period))
        elif fresh and self._stale:
            self._stale = False
            self._fault_told = False
            self._events.append(STATE_BACK)
            self._resync = self._awaiting = True
        if self._stale and now - self._untrusted_since > self.cfg.connect_timeout_s:
            last = self.guard.last_fault if not trusted else None
            raise DeviceError(
                f"no trusted {JOINT_STATE} on {self.cfg.topic('joint_states')} for "
                f"{self.cfg.connect_timeout_s:g} s" + (f": the last refused: {last}" if last else ": none arrived")
            )
        if self._stale or self._paused or self._awaiting:
            self._hold()
            return
        q_target = np.asarray(q_target, float)
        if q_target.shape != (len(self.cfg.joints),) or not np.isfinite(q_target).all():
            self._hold()  # a caller's bad command never leaves (and is not a reason to stop holding)
            return
        q = self._limited(q_target)
        if self.cfg.command == "twist":
            sent = self._twist_values(*twist_between(self._fk, self._last_sent, q, self.period))
            self._send(self.codec.twist(*sent))
        else:
            sent = q
            self._send(self.codec.command(q))
        now = self.clock()
        with self._lock:
            if self._pending_t is None:  # the oldest unanswered command: round trips err long, not short
                self._pending_t = now
            measured = self._q.copy()
        self.sent_log.append((now, sent, measured))
        self._last_sent = q
        self.commands_sent += 1

    def _limited(self, q_target: np.ndarray) -> np.ndarray:
        """``q_target`` brought within one period's joint and tool travel of the last command."""
        lim = self.limits
        dt, last = self.period, self._last_sent
        step = np.clip(q_target, lim.lower, lim.upper) - last
        step = np.clip(step, -self.cfg.max_joint_speed * dt, self.cfg.max_joint_speed * dt)
        moved = float(np.linalg.norm(self._fk(last + step)[:3, 3] - self._fk(last)[:3, 3]))
        cap = self.cfg.max_tool_speed * dt
        if moved > cap:
            step = step * (cap / moved)
        # the last word: within the joint limits, whatever the anchor was (clipping only shortens)
        return np.clip(last + step, lim.lower, lim.upper)

    def _twist_values(self, lin: np.ndarray, ang: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A tool twist (m/s, rad/s) in the configured units (MoveIt Servo's unitless: / scale, in [-1, 1])."""
        c = self.cfg
        if c.twist_units == "unitless":
            lin = np.clip(lin / c.twist_scale[0], -1, 1)
            ang = np.clip(ang / c.twist_scale[1], -1, 1)
        return lin, ang

    def _hold(self) -> None:
        if self._hold_left <= 0:
            return
        self._hold_left -= 1
        if self.cfg.command == "twist":
            self._send(self.codec.twist(np.zeros(3), np.zeros(3)))
        else:
            self._send(self.codec.command(self._last_sent))

    # -- the tool ---------------------------------------------------------------------------------
    def set_tool(self, on: bool) -> None:
        """Switch the tool on or off on the arm (a tool topic, where the configuration names one).
        Off is sent every time, as the safe state; on once until it is off again."""
        if on and self._tool_on:
            return
        self._tool_on = bool(on)
        if self._send_tool:
            self._send_tool(self.codec.tool(bool(on)))

    def stats(self) -> dict:
        """What arrived, what was refused and why, what was sent (for robot-echo and the bench)."""
        return {
            **self.link.stats(),
            "commands_sent": self.commands_sent,
            "stale": self._stale,
            "state_age_s": round(self.state_age(), 4),
        }

    def close(self) -> None:
        """Hold the arm where it is (when it was being commanded) and close the Zenoh link."""
        if self._last_sent is not None and not self._stale:
            self._hold_left = 1
            self._hold()
        self.link.close()


def _unread(data: bytes) -> None:
    """A sample heard only to say who sent it."""
    return None


def open_ros2(scene: Scene, cfg: Ros2Config) -> Robot:
    """The arm ``cfg`` reaches and the world its topics report, for ``scene`` (fitted to that arm)."""
    arm = Ros2Arm(cfg)
    try:
        world = Ros2World(scene, cfg, arm.link, arm.tool_pose, report=arm.report_fault)
    except BaseException:
        arm.close()
        raise
    return Robot(arm, world, backend="ros2")


def _check(spec: RobotSpec, arm=None) -> Ros2Config:
    from gesturefsm.robot.armfile import load_arm

    if arm is None and spec.arm is not None:
        arm = load_arm(spec.arm)
    return parse_config(spec.options, spec.file or "<robot>", spec.line, arm)


def _open(spec: RobotSpec, scene: Scene, gui: bool) -> Robot:
    return open_ros2(scene, _check(spec, scene.arm))


BACKEND = Backend(_check, _open, "a ROS 2 arm over Zenoh (the ros2 extra)")  # the entry point gesturefsm.backends:ros2
