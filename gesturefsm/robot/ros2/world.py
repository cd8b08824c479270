"""The task world of a ROS 2 arm: what its perception topics report of the objects.

Each object of the scene may have a ``geometry_msgs/PoseStamped`` topic (a box, each drawer
socket's handle, each button's cap); a pose is checked against the object's travel before it is
believed. Contacts arrive on a topic of their own where the robot side reports them. What the
tool holds is decided here as the simulation decides it (the object in the tool's zone), since a
real tool cannot say. Objects never heard of are not observed: guards use the scene's positions
and criteria about them cannot be checked.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from gesturefsm.robot.ros2.config import Ros2Config
from gesturefsm.robot.ros2.link import Link
from gesturefsm.robot.ros2.messages import POSE, STRING, BadMessage
from gesturefsm.robot.scene import Button, Drawer, Scene
from gesturefsm.robot.world import ButtonState, Hold, nearest_object, object_in_zone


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

    def __init__(self, scene: Scene, cfg: Ros2Config, link: Link, tip: Callable[[], tuple[np.ndarray, np.ndarray]]):
        self.scene, self.cfg, self._tip = scene, cfg, tip
        self.codec = link.codec
        self._lock = threading.Lock()
        self._poses: dict[str, np.ndarray] = {}  # object topic -> position
        self._contacts: set | None = None  # since the last contacts() call; None: never heard
        self.hold: Hold | None = None
        self._buttons = {b.name: ButtonState() for b in scene.buttons}
        self._objects = object_topics(scene, cfg) if cfg.objects else {}
        for topic in self._objects:
            link.subscribe(topic, POSE, self.codec.read_pose, lambda p, topic=topic: self._take_pose(topic, p))
        if cfg.contacts:
            link.subscribe(cfg.topic("contacts"), STRING, self.codec.read_contacts, self._take_contacts)

    # -- what arrives (Zenoh threads) ------------------------------------------------------------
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

    def observes(self, name: str) -> bool:
        """True when a pose of this object (every socket, for a drawer) has been received."""
        obj = self.scene.objects()[name]
        with self._lock:
            if isinstance(obj, Drawer):
                return all(self._topic_of(name, k) in self._poses for k in range(obj.sockets))
            return self._topic_of(name) in self._poses
