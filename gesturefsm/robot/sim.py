"""The simulated world: the scene's arm with its tool, a table and the scene's objects, in pybullet.

A small stable interface (as Gymnasium teaches): ``reset(seed)``, ``step(q_target)``,
and observations (``q()``, ``tool_pose()``, object states). DIRECT mode unless
``gui=True``. The arm is any :class:`~gesturefsm.robot.model.ArmModel` (the scene's, the
iiwa by default), its joints found by name. Boxes attach to the tool by a fixed constraint:
a suction cup's when it switches on in the box's zone, a gripper's when its fingers close
there (the fingers close on the box and the constraint holds it: docs/design.md says why
not friction alone); a drawer's sockets are prismatic joints with limits; a button's cap is a
prismatic joint held up by a weak position motor (its spring), so it clicks down under the
tool and springs back.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.robot.robotspec import Backend, RobotSpec
from gesturefsm.robot.armfile import default_arm
from gesturefsm.robot.model import TOOL_LINK, ArmModel
from gesturefsm.robot.robot import Robot
from gesturefsm.robot.scene import BUTTON_CAP_H, BUTTON_HOUSING_H, Box, Button, Drawer, Scene
from gesturefsm.robot.world import ButtonState, nearest_object, object_in_zone

SPRING_FORCE = 6.0  # N holding a button cap up
SOCKET_FRICTION = 5.0  # N resisting a socket's slide when nobody holds it
FINGER_FORCE = 40.0  # N (or N m) a gripper's finger closes with
FINGER_SPEED = 0.5  # m/s or rad/s: a gripper closes in a tenth of a second or so
RELEASE_CLEAR_S = 0.5  # s a gripper's opening fingers may brush what they let go of


def _box_xml(name, size, xyz, rgba="0.7 0.7 0.7 1"):
    sx, sy, sz = size
    x, y, z = xyz
    geo = f'<geometry><box size="{sx:.4f} {sy:.4f} {sz:.4f}"/></geometry>'
    return (
        f'<visual><origin xyz="{x:.4f} {y:.4f} {z:.4f}"/>{geo}<material name="{name}"><color rgba="{rgba}"/>'
        f'</material></visual><collision><origin xyz="{x:.4f} {y:.4f} {z:.4f}"/>{geo}</collision>'
    )


def _inertial(mass=0.5):
    return (
        f'<inertial><mass value="{mass}"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" '
        f'izz="0.001"/></inertial>'
    )


def drawer_urdf(d: Drawer) -> str:
    """A drawer in its own frame: u (x) the slide-out direction, front face at u = 0, z up."""
    depth, width, height = d.size
    wall = 0.01
    h = height / d.sockets
    shell = [
        _box_xml("shell", (depth, width, wall), (-depth / 2, 0, wall / 2)),
        _box_xml("shell", (depth, width, wall), (-depth / 2, 0, height - wall / 2)),
        _box_xml("shell", (depth, wall, height), (-depth / 2, width / 2 - wall / 2, height / 2)),
        _box_xml("shell", (depth, wall, height), (-depth / 2, -width / 2 + wall / 2, height / 2)),
        _box_xml("shell", (wall, width, height), (-depth + wall / 2, 0, height / 2)),
    ] + [_box_xml("shell", (depth, width, wall / 2), (-depth / 2, 0, k * h)) for k in range(1, d.sockets)]
    parts = [f'<robot name="{d.name}"><link name="shell">{_inertial(0)}{"".join(shell)}</link>']
    inner_w, inner_h, inner_d = width - 3 * wall, h - 2 * wall, depth - 2 * wall
    for k in range(d.sockets):
        body = _box_xml("socket", (inner_d, inner_w, inner_h), (-inner_d / 2, 0, 0), "0.8 0.6 0.3 1")
        handle = _box_xml("handle", (0.02, 0.06, 0.02), (0.01, 0, 0), "0.2 0.2 0.2 1")
        parts.append(f'<link name="socket_{k}">{_inertial(0.3)}{body}{handle}</link>')
        parts.append(
            f'<joint name="slide_{k}" type="prismatic"><parent link="shell"/><child link="socket_{k}"/>'
            f'<origin xyz="0 0 {k * h + h / 2:.4f}"/><axis xyz="1 0 0"/>'
            f'<limit lower="0" upper="{d.travel:.4f}" effort="200" velocity="2"/>'
            f'<dynamics damping="2.0" friction="0.0"/></joint>'
        )
    parts.append("</robot>")
    return "".join(parts)


def button_urdf(b: Button) -> str:
    """A button as URDF: a fixed housing and a cap on a prismatic joint travelling ``b.travel`` down."""
    s = b.size
    housing = _box_xml("housing", (s, s, BUTTON_HOUSING_H), (0, 0, BUTTON_HOUSING_H / 2), "0.3 0.3 0.3 1")
    cap_geo = f'<geometry><cylinder radius="{s / 3:.4f}" length="{BUTTON_CAP_H:.4f}"/></geometry>'
    cap = (
        f'<visual><origin xyz="0 0 {BUTTON_CAP_H / 2:.4f}"/>{cap_geo}<material name="red"><color rgba="0.9 0.1 0.1 1"/>'
        f'</material></visual><collision><origin xyz="0 0 {BUTTON_CAP_H / 2:.4f}"/>{cap_geo}</collision>'
    )
    return (
        f'<robot name="{b.name}"><link name="housing">{_inertial(0)}{housing}</link>'
        f'<link name="cap">{_inertial(0.05)}{cap}</link>'
        f'<joint name="press" type="prismatic"><parent link="housing"/><child link="cap"/>'
        f'<origin xyz="0 0 {BUTTON_HOUSING_H:.4f}"/><axis xyz="0 0 1"/>'
        f'<limit lower="{-b.travel:.4f}" upper="0" effort="50" velocity="1"/>'
        f'<dynamics damping="0.5"/></joint></robot>'
    )


def _write(text: str, name: str) -> str:
    d = Path(tempfile.mkdtemp(prefix="gesturefsm_scene_"))
    path = d / f"{name}.urdf"
    path.write_text(text)
    return str(path)


@dataclass
class ToolHold:
    """What the suction tool holds: a box (constraint id) or a socket (drawer, index, offset)."""

    name: str
    constraint: int | None = None
    socket: tuple[str, int] | None = None
    grab_offset: float = 0.0  # socket opening minus the tool's position along the axis at attach
    events: list = field(default_factory=list)


class Simulation:
    """The robot and its scene in one pybullet client (each instance its own): the ``sim``
    backend, both the :class:`~gesturefsm.robot.arm.Arm` and the
    :class:`~gesturefsm.robot.world.TaskWorld`, since one physics moves the arm and the objects."""

    physics = True  # contacts and every object's state are simulated
    realtime = False  # runs as fast as the loop steps it
    stale = False  # its state is never old

    def __init__(
        self, scene: Scene, gui: bool = False, dt: float = 1 / 100, substeps: int = 1, arm: ArmModel | None = None
    ):
        from gesturefsm.robot.bullet import connect

        p, self.cid = connect(gui)
        self.p = p
        self.scene = scene
        self.dt, self.substeps = dt, substeps
        p.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        p.setTimeStep(dt, physicsClientId=self.cid)
        t = scene.table
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=(t.size / 2).tolist(), physicsClientId=self.cid)
        vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=(t.size / 2).tolist(), rgbaColor=[0.6, 0.5, 0.4, 1], physicsClientId=self.cid
        )
        self.table = p.createMultiBody(0, col, vis, t.center.tolist(), physicsClientId=self.cid)
        self.model = arm or getattr(scene, "arm", None) or default_arm()
        from gesturefsm.robot.bullet import load_urdf

        self.robot = load_urdf(
            p, self.model.urdf_file(), self.cid, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE
        )
        # pybullet numbers joints in its own order: find ours by name (a link's index is its joint's)
        from gesturefsm.robot.bullet import body_indices

        by_joint, by_link = body_indices(p, self.robot, self.cid)
        self.joints = [by_joint[name] for name in self.model.joint_names]
        self.dof = len(self.joints)
        self.tool_link = by_link[TOOL_LINK]
        self.fingers = [(by_joint[f.joint], f) for f in self.model.fingers]
        self.drawn_joints = self.joints + [j for j, _ in self.fingers]  # what a picture of the arm poses
        # the links that touch what the tool acts on without it being a collision: the tool, and a
        # gripper's hand and fingers
        self.tool_links = {self.tool_link}
        if self.model.tool == "gripper":
            chain = self.model.urdf.chain(self.model.end_effector)
            last = max(k for k, j in enumerate(chain) if j.movable)
            self.tool_links |= {by_link[j.child] for j in chain[last + 1 :] if j.child in by_link}
            self.tool_links |= {k for k, _ in self.fingers}
            wrist = chain[last].child
            if wrist in by_link:
                self.tool_links.add(by_link[wrist])
        self.names: dict[int, str] = {self.table: "table", self.robot: "robot"}
        self.bodies: dict[str, int] = {}
        for box in scene.boxes:
            half = (box.size / 2).tolist()
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.cid)
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=half, rgbaColor=[0.2, 0.5, 0.9, 1], physicsClientId=self.cid
            )
            self.bodies[box.name] = p.createMultiBody(
                box.mass, col, vis, box.position.tolist(), physicsClientId=self.cid
            )
        for d in scene.drawers:
            yaw = math.atan2(d.axis_vec[1], d.axis_vec[0])
            self.bodies[d.name] = p.loadURDF(
                _write(drawer_urdf(d), d.name),
                d.position.tolist(),
                p.getQuaternionFromEuler([0, 0, yaw]),
                useFixedBase=True,
                physicsClientId=self.cid,
            )
        for b in scene.buttons:
            self.bodies[b.name] = p.loadURDF(
                _write(button_urdf(b), b.name), b.position.tolist(), useFixedBase=True, physicsClientId=self.cid
            )
        self.names.update({v: k for k, v in self.bodies.items()})
        self.hold: ToolHold | None = None
        self._released: tuple[str, float] | None = None  # what the tool let go of last, and when
        self.tool_on = False
        self.buttons = {b.name: ButtonState() for b in scene.buttons}
        self.time = 0.0
        from gesturefsm.robot.armfit import home_joints

        from gesturefsm.robot.ik import IKSolver

        self.home_q = home_joints(scene, IKSolver(self.model))
        self.reset()

    # -- lifecycle ---------------------------------------------------------------
    def reset(self, seed: int | None = None, q: np.ndarray | None = None) -> None:
        """Put the arm at ``q`` (home by default) and every object back where the scene has it;
        release the tool, zero the clicks and the clock."""
        q = self.home_q if q is None else q
        p, c = self.p, self.cid
        self.release()
        self.tool_on = False
        for j, v in zip(self.joints, q):
            p.resetJointState(self.robot, j, float(v), physicsClientId=c)
        for j, f in self.fingers:
            p.resetJointState(self.robot, j, f.open, physicsClientId=c)
        for box in self.scene.boxes:
            p.resetBasePositionAndOrientation(
                self.bodies[box.name], box.position.tolist(), [0, 0, 0, 1], physicsClientId=c
            )
        for d in self.scene.drawers:
            for k in range(d.sockets):
                p.resetJointState(self.bodies[d.name], k, 0.0, physicsClientId=c)
        for b in self.scene.buttons:
            p.resetJointState(self.bodies[b.name], 0, 0.0, physicsClientId=c)
        self.buttons = {b.name: ButtonState() for b in self.scene.buttons}
        self.q_target = np.array(q, float)
        self.time = 0.0
        self._passive_motors()

    def picture(self, camera) -> np.ndarray:
        """The scene now as ``camera`` (a :class:`~gesturefsm.robot.render.SceneCamera`) sees it."""
        return camera.image(self)

    def renderer(self):
        """The scene's camera view, drawn in a process of its own (:mod:`gesturefsm.robot.mirror`),
        or None for a scene made in code (the mirror loads the scene's file)."""
        from gesturefsm.robot.mirror import SceneRenderer

        return SceneRenderer(self) if getattr(self.scene, "path", None) else None

    def close(self) -> None:
        """Disconnect from pybullet (again: nothing)."""
        if self.cid is not None:
            self.p.disconnect(physicsClientId=self.cid)
            self.cid = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- stepping ------------------------------------------------------------------
    def _finger_motors(self) -> None:
        """A gripper's fingers closing while the tool is on, opening when it is off."""
        p, c = self.p, self.cid
        for j, f in self.fingers:
            p.setJointMotorControl2(
                self.robot,
                j,
                p.POSITION_CONTROL,
                targetPosition=f.closed if self.tool_on else f.open,
                force=FINGER_FORCE,
                maxVelocity=FINGER_SPEED,
                physicsClientId=c,
            )

    def _passive_motors(self) -> None:
        p, c = self.p, self.cid
        self._finger_motors()
        for b in self.scene.buttons:
            p.setJointMotorControl2(
                self.bodies[b.name],
                0,
                p.POSITION_CONTROL,
                targetPosition=0.0,
                force=SPRING_FORCE,
                positionGain=0.3,
                physicsClientId=c,
            )
        for d in self.scene.drawers:
            held = self.hold.socket if self.hold and self.hold.socket else None
            for k in range(d.sockets):
                if held == (d.name, k):
                    continue
                p.setJointMotorControl2(
                    self.bodies[d.name],
                    k,
                    p.VELOCITY_CONTROL,
                    targetVelocity=0.0,
                    force=SOCKET_FRICTION,
                    physicsClientId=c,
                )

    def step(self, q_target: np.ndarray) -> None:
        """Advance one control period (``substeps * dt``) with the arm servoing to ``q_target``."""
        p, c = self.p, self.cid
        self.q_target = np.asarray(q_target, float)
        p.setJointMotorControlArray(
            self.robot,
            self.joints,
            p.POSITION_CONTROL,
            targetPositions=self.q_target.tolist(),
            forces=[300.0] * self.dof,
            positionGains=[0.9] * self.dof,
            physicsClientId=c,
        )
        for _ in range(self.substeps):
            if self.hold and self.hold.socket:
                self._drive_socket()
            p.stepSimulation(physicsClientId=c)
        self.time += self.substeps * self.dt
        self._update_buttons()

    @property
    def period(self) -> float:
        """The control period (s): ``substeps`` physics steps of ``dt``."""
        return self.substeps * self.dt

    def _update_buttons(self) -> None:
        for b in self.scene.buttons:
            self.buttons[b.name].update(-self.button_position(b.name), b.travel)

    # -- observations ---------------------------------------------------------------
    def q(self) -> np.ndarray:
        """The joint positions (rad)."""
        states = self.p.getJointStates(self.robot, self.joints, physicsClientId=self.cid)
        return np.array([s[0] for s in states])

    def qd(self) -> np.ndarray:
        """The joint velocities (rad/s)."""
        states = self.p.getJointStates(self.robot, self.joints, physicsClientId=self.cid)
        return np.array([s[1] for s in states])

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool tip position and orientation (xyzw) in the base frame (the world, here)."""
        s = self.p.getLinkState(self.robot, self.tool_link, computeForwardKinematics=True, physicsClientId=self.cid)
        return np.array(s[4]), np.array(s[5])

    def box_position(self, name: str) -> np.ndarray:
        """Where a box is now (m, base frame)."""
        pos, _ = self.p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=self.cid)
        return np.array(pos)

    def socket_opening(self, drawer: str, k: int) -> float:
        """How far socket ``k`` of a drawer is open (m)."""
        return float(self.p.getJointState(self.bodies[drawer], k, physicsClientId=self.cid)[0])

    def button_position(self, name: str) -> float:
        """The button cap's joint position (m; 0 up, negative pressed)."""
        return float(self.p.getJointState(self.bodies[name], 0, physicsClientId=self.cid)[0])

    def clicks(self, name: str) -> int:
        """How often a button was pressed since the reset."""
        return self.buttons[name].clicks

    def observes(self, name: str) -> bool:
        """True: the simulation knows every object's state."""
        return True

    def contradicted(self, name: str) -> str | None:
        """None: the simulation's state is its own."""
        return None

    def pause(self, reason: str | None) -> None:
        """Nothing to do: the controller brings the simulated arm to a stop itself."""

    def take_resync(self) -> bool:
        """False: the simulation never needs a resync."""
        return False

    def events(self) -> list[str]:
        """No events: the simulated arm is never stale."""
        return []

    def contacts(self) -> list[tuple[str, str]]:
        """Robot links touching anything but what the tool is meant to touch."""
        p, c = self.p, self.cid
        out = set()
        held = self.hold.name if self.hold else None
        for cp in p.getContactPoints(bodyA=self.robot, physicsClientId=c):
            other, link = cp[2], cp[3]
            name = self.names.get(other, str(other))
            if other == self.robot:
                continue
            just_let_go = (
                self._released is not None
                and name == self._released[0]
                and self.time - self._released[1] < RELEASE_CLEAR_S
            )
            if link in self.tool_links and (
                name == held or name in self.buttons or name in self._in_zone() or just_let_go
            ):
                continue  # the tool on its object, pressing a button, touching what it is about to hold or just let go
            out.add((f"link_{link}" if link not in self.tool_links else "tool", name))
        return sorted(out)

    def _in_zone(self) -> set[str]:
        found = object_in_zone(self)
        return {found[0]} if found is not None else set()

    # -- the tool ---------------------------------------------------------------------
    def nearest_object(self) -> tuple[str | None, float, tuple | None]:
        """The object whose action point is nearest the tool tip: (name, distance, socket index)."""
        return nearest_object(self.scene, self.tool_pose()[0], self.box_position, self.socket_opening)

    def zone_of(self, name: str) -> float:
        """The action zone radius of an object (m)."""
        return self.scene.objects()[name].zone

    def set_tool(self, on: bool) -> None:
        """Suction on or off, or a gripper's fingers closing or opening; what it holds is the
        world's part (:meth:`attach`, :meth:`release`)."""
        self.tool_on = bool(on)
        self._finger_motors()

    def attach(self) -> str | None:
        """Suction on: hold the box or socket in whose zone the tool is. Returns what it holds."""
        if self.hold:
            return self.hold.name
        found = object_in_zone(self)
        if found is None:
            return None
        name, obj, k = found
        p, c = self.p, self.cid
        if isinstance(obj, Box):
            tip, orn = self.tool_pose()
            pos, borne = p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=c)
            inv_p, inv_o = p.invertTransform(tip.tolist(), orn.tolist())
            rel_p, rel_o = p.multiplyTransforms(inv_p, inv_o, pos, borne)
            cons = p.createConstraint(
                self.robot,
                self.tool_link,
                self.bodies[name],
                -1,
                p.JOINT_FIXED,
                [0, 0, 0],
                rel_p,
                [0, 0, 0],
                rel_o,
                physicsClientId=c,
            )
            p.changeConstraint(cons, maxForce=200, physicsClientId=c)
            self.hold = ToolHold(name, constraint=cons)
            return name
        if isinstance(obj, Drawer):
            tip, _ = self.tool_pose()
            along = float(tip @ obj.axis_vec)
            self.hold = ToolHold(name, socket=(name, k), grab_offset=self.socket_opening(name, k) - along)
            return name
        return None  # buttons are pressed, not held

    def release(self) -> str | None:
        """Tool off: drop what it holds. Returns its name, or None."""
        if not self.hold:
            return None
        name = self.hold.name
        self._released = (name, self.time)
        if self.hold.constraint is not None:
            self.p.removeConstraint(self.hold.constraint, physicsClientId=self.cid)
        self.hold = None
        self._passive_motors()
        return name

    def _drive_socket(self) -> None:
        """The held socket follows the tool along its slide axis; the joint limit stops it."""
        name, k = self.hold.socket
        d = next(dr for dr in self.scene.drawers if dr.name == name)
        tip, _ = self.tool_pose()
        want = float(np.clip(tip @ d.axis_vec + self.hold.grab_offset, 0.0, d.travel))
        self.p.setJointMotorControl2(
            self.bodies[name],
            k,
            self.p.POSITION_CONTROL,
            targetPosition=want,
            force=200.0,
            positionGain=0.8,
            physicsClientId=self.cid,
        )


def _check(spec: RobotSpec) -> None:
    if spec.options:
        from gesturefsm.errors import ConfigError

        raise ConfigError(
            f"robot: the sim backend takes no options, got {', '.join(map(str, spec.options))}", spec.file, spec.line
        )


def _open(spec: RobotSpec, scene: Scene, gui: bool) -> Robot:
    sim = Simulation(scene, gui=gui)
    return Robot(sim, sim, sim.renderer, sim.picture, "sim")


BACKEND = Backend(_check, _open, "the pybullet simulation (default)")  # the entry point gesturefsm.backends:sim
