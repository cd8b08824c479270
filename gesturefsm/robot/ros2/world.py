"""The task world of a ROS 2 arm: what its perception topics report of the objects.

Each object of the scene may have a ``geometry_msgs/PoseStamped`` topic (a box, each drawer
socket's handle, each button's cap); a pose is checked before it is believed: a box on or above
the table, a socket or a cap within its travel, no faster than an object moves
(:data:`MAX_OBJECT_SPEED`), and from one publisher. A pose that fails is refused; one that
contradicts what the stream said (a jump, a second publisher, a box off the table) also makes
the object's state untrusted for the rest of the run: a fault event names it, and criteria
about it say it cannot be believed, so a stranger's pose can never make a run pass. Contacts arrive on a topic of their own where the robot side reports them. What the
tool holds is decided here as the simulation decides it (the object in the tool's zone), since a
real tool cannot say. Objects never heard of are not observed: guards use the scene's positions
and criteria about them cannot be checked.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from gesturefsm.robot.ros2.config import Ros2Config
from gesturefsm.robot.ros2.link import Link
from gesturefsm.robot.ros2.messages import POSE, STRING, BadMessage
from gesturefsm.robot.ros2.trust import OneSender
from gesturefsm.robot.scene import Button, Drawer, Scene
from gesturefsm.robot.world import ButtonState, Hold, nearest_object, object_in_zone


MAX_OBJECT_SPEED = 3.0  # m/s: faster than a box falls from a table's height or any tool carries it
POSE_JITTER_M = 0.01  # m: perception noise allowed on top of that, between two poses
ABOVE_TABLE_M = 1.0  # m (times the scene's scale): how high a box may be carried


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


class Ros2World:
    """The objects as a ROS 2 robot side reports them, heard on ``link``; ``tip()`` is where the
    tool is (the arm's measured pose)."""

    physics = False

    def __init__(
        self,
        scene: Scene,
        cfg: Ros2Config,
        link: Link,
        tip: Callable[[], tuple[np.ndarray, np.ndarray]],
        report: Callable[[str], None] = lambda what: None,
        clock: Callable[[], float] = time.monotonic,
    ):
        """``report(what)``: a contradiction of the world, for the arm's fault events."""
        self.scene, self.cfg, self._tip = scene, cfg, tip
        self._report, self._clock = report, clock
        self.codec = link.codec
        self._lock = threading.Lock()
        self._poses: dict[str, np.ndarray] = {}  # object topic -> position
        self._heard: dict[str, float] = {}  # object topic -> when its last pose came
        self._senders: dict[str, OneSender] = {}  # object topic, and the contacts' -> its one publisher
        self._contradicted: dict[str, str] = {}  # object name -> why its state is not believed
        self._contacts: set | None = None  # since the last contacts() call; None: never heard
        self.hold: Hold | None = None
        self._buttons = {b.name: ButtonState() for b in scene.buttons}
        self._objects = object_topics(scene, cfg) if cfg.objects else {}
        for topic in self._objects:
            link.subscribe(
                topic, POSE, self.codec.read_pose, lambda p, who, topic=topic: self._take_pose(topic, p, who), True
            )
        if cfg.contacts:
            link.subscribe(cfg.topic("contacts"), STRING, self.codec.read_contacts, self._take_contacts, True)

    # -- what arrives (Zenoh threads) ------------------------------------------------------------
    def _contradict(self, name: str, topic: str, why: str) -> None:
        """The stream of ``name`` said two things: its state is not believed from now on."""
        with self._lock:
            first = name not in self._contradicted
            self._contradicted.setdefault(name, why)
        if first:
            self._report(f"{topic}: {why}")
        raise BadMessage(f"{topic}: {why}")

    def _take_pose(self, topic: str, p: np.ndarray, who: str | None = None) -> None:
        name, obj, k = self._objects[topic]
        now = self._clock()
        with self._lock:
            heard = self._heard.get(topic)
            last = self._poses.get(topic)
            sender = self._senders.setdefault(topic, OneSender())
            before = sender.who
            second = sender.offer(who, now)
        if second:
            self._contradict(name, topic, second)
        if who != before:
            last = None  # a new publisher (the robot side restarted): its first pose starts the stream afresh
        if not isinstance(obj, (Button, Drawer)):  # a box: on or above the table
            t = self.scene.table
            lo, hi = t.center - t.size / 2, t.center + t.size / 2
            margin = 0.1 * self.scene.scale
            top = hi[2]
            if (
                (p[:2] < lo[:2] - margin).any()
                or (p[:2] > hi[:2] + margin).any()
                or not (top - 0.05 * self.scene.scale <= p[2] <= top + ABOVE_TABLE_M * self.scene.scale)
            ):
                self._contradict(name, topic, f"a box at {np.round(p, 3).tolist()}, not on or above the table")
        if last is not None:
            moved, dt = float(np.linalg.norm(p - last)), now - heard
            if moved > MAX_OBJECT_SPEED * dt + POSE_JITTER_M:
                self._contradict(
                    name, topic, f"jumped {moved:.3f} m in {dt * 1e3:.1f} ms (at most {MAX_OBJECT_SPEED:g} m/s)"
                )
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
            self._heard[topic] = now

    def _take_contacts(self, pairs, who: str | None = None) -> None:
        topic = self.cfg.topic("contacts")
        with self._lock:
            second = self._senders.setdefault(topic, OneSender()).offer(who, self._clock())
        if second:
            with self._lock:
                first = "contacts" not in self._contradicted  # said once
                self._contradicted.setdefault("contacts", second)
            if first:
                self._report(f"{topic}: {second}")
            raise BadMessage(f"{topic}: {second}")
        with self._lock:
            self._contacts = (self._contacts or set()) | set(pairs)

    # -- the protocol ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Nothing held, every click forgotten (the objects are where perception says)."""
        self.hold = None
        with self._lock:
            self._buttons = {b.name: ButtonState() for b in self.scene.buttons}

    def attach(self) -> str | None:
        """The tool is on: it holds what is in its zone (a real tool cannot say)."""
        if self.hold:
            return self.hold.name
        found = object_in_zone(self)
        if found is None or isinstance(found[1], Button):
            return None
        name, _, k = found
        self.hold = Hold(name, (name, k) if k is not None else None)
        return name

    def release(self) -> str | None:
        """The tool is off. Returns what it held, or None."""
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
        return nearest_object(self.scene, self._tip()[0], self.box_position, self.socket_opening)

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

    def contradicted(self, name: str) -> str | None:
        """Why this object's state (or, as ``contacts``, the contacts reported) is not believed
        (its stream contradicted itself), or None."""
        with self._lock:
            return self._contradicted.get(name)

    def observes(self, name: str) -> bool:
        """True when a pose of this object (every socket, for a drawer) has been received, and its
        stream never contradicted itself."""
        obj = self.scene.objects()[name]
        with self._lock:
            if name in self._contradicted:
                return False
            if isinstance(obj, Drawer):
                return all(self._topic_of(name, k) in self._poses for k in range(obj.sockets))
            return self._topic_of(name) in self._poses
