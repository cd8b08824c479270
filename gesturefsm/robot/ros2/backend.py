"""The ``ros2`` robot backend: a ROS 2 arm reached over Zenoh, as a :class:`Robot`.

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

Objects come from ``PoseStamped`` topics when the robot side publishes them;
without them the scene's positions stand in for guards and :meth:`observes` says
False, so criteria about them cannot be checked.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import deque

import numpy as np

from gesturefsm.errors import DeviceError
from gesturefsm.robot.interface import STATE_BACK, STATE_FAULT, STATE_STALE, Hold, nearest_object
from gesturefsm.robot.ros2.config import RESET_WAIT_S, Ros2Config
from gesturefsm.robot.ros2.link import Link
from gesturefsm.robot.ros2.messages import JOINT_STATE, POSE, STRING, STYLE_TYPES, BadMessage
from gesturefsm.robot.ros2.trust import StateGuard
from gesturefsm.robot.scene import Button, Drawer, Scene
from gesturefsm.robot.sim import ButtonState


def object_topics(scene: Scene, cfg: Ros2Config) -> dict[str, tuple[str, object, int | None]]:
    """topic -> (object name, object, socket index): a box, each drawer socket's handle, a button's cap."""
    tpl = cfg.topic("objects")
    out = {}
    for o in scene.objects().values():
        if isinstance(o, Drawer):
            for k in range(o.sockets):
                out[tpl.format(name=f"{o.name}/socket_{k}")] = (o.name, o, k)
        else:
            out[tpl.format(name=o.name)] = (o.name, o, None)
    return out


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


class Ros2Robot:
    """A ROS 2 arm over Zenoh (see the module docstring for what it guarantees)."""

    physics = False
    realtime = True

    def __init__(self, scene: Scene, cfg: Ros2Config, clock=time.monotonic):
        from gesturefsm.robot.ik import IKSolver
        from gesturefsm.robot.model import joint_limits

        self.scene, self.cfg, self.clock = scene, cfg, clock
        self.limits = joint_limits()
        self.guard = StateGuard(cfg.joints, self.limits.lower, self.limits.upper, cfg.max_joint_speed, cfg.trust_s)
        self._fault: str | None = None  # the first fault since the stream was last trusted
        self._fault_told = False  # ... and whether it was an event yet
        self._untrusted_since: float | None = None
        self.link = Link(cfg)
        self.codec = self.link.codec
        self.ik = IKSolver()
        self._lock = threading.Lock()
        self._got_state = threading.Event()
        self._q: np.ndarray | None = None
        self._qd: np.ndarray | None = None
        self._rx_t = -math.inf
        self._state_seq = 0
        self._poses: dict[str, np.ndarray] = {}  # object topic -> position
        self._contacts: set | None = None  # since the last contacts() call; None: never heard
        self.hold: Hold | None = None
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
        self._buttons = {b.name: ButtonState() for b in scene.buttons}
        self._objects = object_topics(scene, cfg) if cfg.objects else {}

        self.state_key = self.link.subscribe(
            cfg.topic("joint_states"), JOINT_STATE, self.codec.read_joint_state, self._take_state
        )
        for topic, (name, obj, k) in self._objects.items():
            self.link.subscribe(topic, POSE, self.codec.read_pose, lambda p, topic=topic: self._take_pose(topic, p))
        if cfg.contacts:
            self.link.subscribe(cfg.topic("contacts"), STRING, self.codec.read_contacts, self._take_contacts)
        style = cfg.command
        self._send = self.link.publisher(cfg.topic(style), STYLE_TYPES[style])
        self._send_tool = (
            self.link.publisher(cfg.topic("tool"), cfg.tool_type, must_arrive=True) if cfg.topic("tool") else None
        )
        if not self._got_state.wait(cfg.connect_timeout_s):
            self.link.close()
            if self.guard.last_fault is not None:
                raise DeviceError(
                    f"no trusted {JOINT_STATE} on {cfg.topic('joint_states')} within {cfg.connect_timeout_s:g} s "
                    f"from {cfg.endpoint}: {self.guard.faults} refused, the last: {self.guard.last_fault}"
                )
            raise DeviceError(
                f"no {JOINT_STATE} on {cfg.topic('joint_states')} (Zenoh key {self.state_key}) "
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
    def _take_state(self, value) -> None:
        q, qd = value
        now = self.clock()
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

    def _take_pose(self, topic: str, p: np.ndarray) -> None:
        name, obj, k = self._objects[topic]
        if isinstance(obj, Button):
            depth = obj.action_point[2] - p[2]
            if not (-0.05 < depth < obj.travel * 2 + 0.01):
                raise BadMessage(f"{topic}: button cap {depth:.3f} m below its top, outside its travel")
            with self._lock:
                self._buttons[name].update(depth, obj.travel)
        elif isinstance(obj, Drawer):
            opening = float((p - obj.handle_point(k, 0.0)) @ obj.axis_vec)
            if not (-0.05 < opening < obj.travel + 0.05):
                raise BadMessage(f"{topic}: socket {opening:.3f} m open, outside its travel")
        with self._lock:
            self._poses[topic] = p

    def _take_contacts(self, pairs) -> None:
        with self._lock:
            self._contacts = (self._contacts or set()) | set(pairs)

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
        self.release()
        self._time = 0.0
        self._buttons = {b.name: ButtonState() for b in self.scene.buttons}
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
            return np.zeros(7) if self._qd is None else self._qd.copy()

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
        if q_target.shape != (7,) or not np.isfinite(q_target).all():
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

    # -- the tool and the scene ---------------------------------------------------------------------
    def attach(self) -> str | None:
        """Tool on; what it holds is what was in the tool's zone (a real tool cannot say)."""
        if self.hold:
            return self.hold.name
        if self._send_tool:
            self._send_tool(self.codec.tool(True))
        name, dist, k = self.nearest_object()
        if name is None or dist > self.zone_of(name) or isinstance(self.scene.objects()[name], Button):
            return None
        self.hold = Hold(name, (name, k) if k is not None else None)
        return name

    def release(self) -> str | None:
        """Tool off (sent to the arm). Returns what it held, or None."""
        if self._send_tool:
            self._send_tool(self.codec.tool(False))
        name = self.hold.name if self.hold else None
        self.hold = None
        return name

    def contacts(self) -> list[tuple[str, str]] | None:
        """Link contacts received since the last call, sorted; None when none were ever received."""
        with self._lock:
            if self._contacts is None:
                return None
            out, self._contacts = sorted(self._contacts), set()
        return out

    def nearest_object(self) -> tuple[str | None, float, int | None]:
        """The object whose action point is nearest the tool tip: (name, distance in m, socket)."""
        return nearest_object(self.scene, self.tool_pose()[0], self.box_position, self.socket_opening)

    def zone_of(self, name: str) -> float:
        """The action zone radius of an object (m)."""
        return self.scene.objects()[name].zone

    def _topic_of(self, name: str, k: int | None = None) -> str | None:
        if not self._objects:
            return None
        return self.cfg.topic("objects").format(name=name if k is None else f"{name}/socket_{k}")

    def box_position(self, name: str) -> np.ndarray:
        """Where a box is (m, base frame): its received pose, else the scene's position."""
        with self._lock:
            p = self._poses.get(self._topic_of(name))
        return p.copy() if p is not None else self.scene.objects()[name].position.copy()

    def socket_opening(self, drawer: str, k: int) -> float:
        """How far socket ``k`` of a drawer is open (m) from its received handle pose; 0 when unseen."""
        with self._lock:
            p = self._poses.get(self._topic_of(drawer, k))
        if p is None:
            return 0.0
        d = self.scene.objects()[drawer]
        return float(np.clip((p - d.handle_point(k, 0.0)) @ d.axis_vec, 0.0, d.travel))

    def clicks(self, name: str) -> int:
        """How often a button was pressed since the reset, counted from its received cap poses."""
        with self._lock:
            return self._buttons[name].clicks

    def observes(self, name: str) -> bool:
        """True when a pose of this object (every socket, for a drawer) has been received."""
        obj = self.scene.objects()[name]
        with self._lock:
            if isinstance(obj, Drawer):
                return all(self._topic_of(name, k) in self._poses for k in range(obj.sockets))
            return self._topic_of(name) in self._poses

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
