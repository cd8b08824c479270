"""The ``kinematic`` robot backend: the arm as ideal joint servos and the objects moved by rule.

No physics engine: each control period every joint moves towards its target by at most the
joint speed limit, the tool pose comes from the arm's forward kinematics, a held box keeps its
place relative to the tool, a held drawer socket slides with the tool along its axis within its
travel, a released box drops straight down to the table, and a button's cap is pushed down by
the tool tip above it. It needs no physics engine, so it suits checks of a behaviour's logic
where physics is beside the point. What it does not
simulate, it does not claim: there are no contacts (``contacts()`` is None, so a collision
criterion cannot be checked) and no dynamics (a box lifted past another passes through it).

It is also the smallest complete backend: one module with an :class:`~gesturefsm.robot.arm.Arm`,
a :class:`~gesturefsm.robot.world.TaskWorld` and the :class:`~gesturefsm.robot.robotspec.Backend`
it offers as :data:`BACKEND`, plus its entry point in ``gesturefsm.backends``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gesturefsm.robot.armfile import default_arm
from gesturefsm.robot.armfit import home_joints
from gesturefsm.robot.ik import IKSolver, matrix_to_quat_xyzw
from gesturefsm.robot.model import ArmModel
from gesturefsm.robot.robot import Robot
from gesturefsm.robot.robotspec import Backend, RobotSpec
from gesturefsm.robot.scene import Box, Drawer, Scene
from gesturefsm.robot.world import ButtonState, Hold, nearest_object, object_in_zone
from gesturefsm.safety_limits import JOINT_SPEED

PERIOD_S = 0.01  # the control period, as the pybullet simulation's


class KinematicArm:
    """The arm's joints as ideal servos, each at most ``max_joint_speed`` rad/s, within its limits."""

    realtime = False  # it runs as fast as the loop steps it
    stale = False  # its state is never old

    def __init__(
        self,
        model: ArmModel | None = None,
        home_q: np.ndarray | None = None,
        max_joint_speed: float = JOINT_SPEED.default,
    ):
        from gesturefsm.robot.armfit import arm_home

        self.model = model or default_arm()
        self.ik = IKSolver(self.model)
        self.limits = self.model.limits
        self.home_q = np.array(arm_home(self.model) if home_q is None else home_q, float)
        self.max_joint_speed = max_joint_speed
        self.tool_on = False
        self.on_step: Callable[[], None] | None = None  # the world following the tool
        self.reset()

    @property
    def period(self) -> float:
        """The control period (s)."""
        return PERIOD_S

    @property
    def time(self) -> float:
        """Seconds of control time since the last reset."""
        return self._time

    def reset(self, seed: int | None = None, q: np.ndarray | None = None) -> None:
        """The arm at ``q`` (home by default), the tool off, the clock at 0 (nothing is random)."""
        self._q = np.clip(np.array(self.home_q if q is None else q, float), self.limits.lower, self.limits.upper)
        self._pose: tuple[bytes, np.ndarray, np.ndarray] | None = None
        self._time = 0.0
        self.tool_on = False

    def step(self, q_target: np.ndarray) -> None:
        """One period towards ``q_target`` (rad, one a joint), each joint by at most its speed limit."""
        want = np.clip(np.asarray(q_target, float), self.limits.lower, self.limits.upper)
        reach = self.max_joint_speed * PERIOD_S
        self._q = self._q + np.clip(want - self._q, -reach, reach)
        self._time += PERIOD_S
        if self.on_step is not None:
            self.on_step()

    def q(self) -> np.ndarray:
        """The joints (rad)."""
        return self._q.copy()

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool tip position and orientation (xyzw) by forward kinematics (once per joint change)."""
        key = self._q.tobytes()
        if self._pose is None or self._pose[0] != key:
            T = self.ik.fk(self._q)
            self._pose = (key, T[:3, 3].copy(), np.asarray(matrix_to_quat_xyzw(T[:3, :3]), float))
        return self._pose[1].copy(), self._pose[2].copy()

    def set_tool(self, on: bool) -> None:
        """Suction on or off, or the gripper closed or open."""
        self.tool_on = bool(on)

    def pause(self, reason: str | None) -> None:
        """Nothing to do: the controller stops commanding motion itself."""

    def take_resync(self) -> bool:
        """False: ideal servos never need a resync."""
        return False

    def events(self) -> list[str]:
        """No events: the state is never stale."""
        return []

    def close(self) -> None:
        """Nothing to release."""


class KinematicWorld:
    """The scene's objects moved by rule as the tool acts on them (see the module docstring)."""

    physics = False  # object states are known, but nothing is simulated by physics: no contacts

    def __init__(self, scene: Scene, arm: KinematicArm):
        self.scene, self.arm = scene, arm
        self.reset()

    def reset(self) -> None:
        """Every box and socket where the scene has it, nothing held, no clicks."""
        self._boxes = {b.name: b.position.astype(float).copy() for b in self.scene.boxes}
        self._openings = {(d.name, k): 0.0 for d in self.scene.drawers for k in range(d.sockets)}
        self._buttons = {b.name: ButtonState() for b in self.scene.buttons}
        self.hold: Hold | None = None
        self._grip = np.zeros(3)  # a held box's offset from the tool, or a socket's opening minus the tool's travel

    def follow(self) -> None:
        """Move what the tool holds and press what it pushes: called after each arm step."""
        tip = self.arm.tool_pose()[0]
        if self.hold is not None and self.hold.socket is None:
            self._boxes[self.hold.name] = tip + self._grip
        elif self.hold is not None:
            d = self.scene.objects()[self.hold.name]
            opening = float(np.clip(tip @ d.axis_vec + self._grip[0], 0.0, d.travel))
            self._openings[self.hold.socket] = opening
        for b in self.scene.buttons:
            top = b.action_point
            over = np.linalg.norm((tip - top)[:2]) <= b.size / 2
            depth = float(np.clip(top[2] - tip[2], 0.0, b.travel)) if over else 0.0
            self._buttons[b.name].update(depth, b.travel)

    def attach(self) -> str | None:
        """Hold the box or socket in whose zone the tool is. Returns its name, or None."""
        if self.hold:
            return self.hold.name
        found = object_in_zone(self)
        if found is None:
            return None
        name, obj, k = found
        tip = self.arm.tool_pose()[0]
        if isinstance(obj, Box):
            self.hold, self._grip = Hold(name), self._boxes[name] - tip
            return name
        if isinstance(obj, Drawer):
            self.hold = Hold(name, (name, k))
            self._grip = np.array([self._openings[(name, k)] - float(tip @ obj.axis_vec), 0.0, 0.0])
            return name
        return None  # buttons are pressed, not held

    def release(self) -> str | None:
        """Let go; a box drops straight down to the table top. Returns what was held, or None."""
        if not self.hold:
            return None
        name, self.hold = self.hold.name, None
        if name in self._boxes:
            box = next(b for b in self.scene.boxes if b.name == name)
            top = float(self.scene.table.center[2] + self.scene.table.size[2] / 2)
            self._boxes[name][2] = top + box.size[2] / 2
        return name

    def contacts(self) -> None:
        """None: contacts are not simulated here."""
        return None

    def nearest_object(self) -> tuple[str | None, float, int | None]:
        """The object whose action point is nearest the tool tip: (name, distance in m, socket)."""
        return nearest_object(self.scene, self.arm.tool_pose()[0], self.box_position, self.socket_opening)

    def zone_of(self, name: str) -> float:
        """The action zone radius of an object (m)."""
        return self.scene.objects()[name].zone

    def box_position(self, name: str) -> np.ndarray:
        """Where a box is (m, base frame)."""
        return self._boxes[name].copy()

    def socket_opening(self, drawer: str, k: int) -> float:
        """How far socket ``k`` of a drawer is open (m)."""
        return self._openings[(drawer, k)]

    def clicks(self, name: str) -> int:
        """How often a button was pressed since the reset."""
        return self._buttons[name].clicks

    def observes(self, name: str) -> bool:
        """True: every object's state is known."""
        return True

    def contradicted(self, name: str) -> str | None:
        """None: the world's state is its own."""
        return None


def open_kinematic(scene: Scene) -> Robot:
    """A kinematic arm at the scene's home pose (where IK reaches it) and its world."""
    arm = KinematicArm(getattr(scene, "arm", None))
    arm.home_q = home_joints(scene, arm.ik)
    arm.reset()
    world = KinematicWorld(scene, arm)
    arm.on_step = world.follow
    return Robot(arm, world, backend="kinematic")


def _check(spec: RobotSpec) -> None:
    if spec.options:
        from gesturefsm.errors import ConfigError

        raise ConfigError(
            f"robot: the kinematic backend takes no options, got {', '.join(map(str, spec.options))}",
            spec.file,
            spec.line,
        )


BACKEND = Backend(
    _check, lambda spec, scene, gui: open_kinematic(scene), "ideal joint servos, objects moved by rule: no physics"
)
