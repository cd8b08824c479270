"""An arm as the code drives it: its URDF, the chain to its tool, its joint limits and its tool.

:class:`ArmModel` is what an arm file (:mod:`gesturefsm.robot.armfile`) becomes once every
default is derived: the joints of the chain from the URDF's root to the end effector, their
limits (the URDF's, the speed tightened by :data:`gesturefsm.safety_limits.JOINT_SPEED`), the
tool (``suction``, ``gripper`` or ``none``) and, for a gripper, its finger joints with their open
and closed positions. :meth:`ArmModel.urdf_text` is the URDF that pybullet and
pytorch-kinematics both load: the original with a mount link above its root (the base's place on
the table), a tool link at the tool tip whose z axis points out of the tool, and every mesh path
made absolute, so both read the same arm.

Glossary: ``q`` joint positions ``(dof,)`` in rad (m for a prismatic joint), in chain order;
frames are named ``T_<parent>_<child>`` (4x4 homogeneous, metres); quaternions in pybullet's
``xyzw`` order unless a name says ``wxyz``. The base frame is the mount's: z up, x forward, the
table top at z = 0.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from gesturefsm.robot.urdf import Urdf, resolve_mesh

TOOLS = ("suction", "gripper", "none")
TOOL_LINK = "gesturefsm_tool"  # the link added at the tool tip
MOUNT_LINK = "gesturefsm_mount"  # the link added above the URDF's root
TOOL_AXES = {"z": (0, 0, 1), "-z": (0, 0, -1), "x": (1, 0, 0), "-x": (-1, 0, 0), "y": (0, 1, 0), "-y": (0, -1, 0)}
ACCELERATION = 8.0  # rad/s^2, every joint: the controller's, below any of the shipped arms' ratings


@dataclass(frozen=True)
class JointLimits:
    """The arm's limits, one value a joint: position (rad), velocity (rad/s), acceleration (rad/s^2)."""

    lower: np.ndarray  # (dof,) rad
    upper: np.ndarray  # (dof,) rad
    velocity: np.ndarray  # (dof,) rad/s used by our controller (at most the URDF's)
    acceleration: np.ndarray  # (dof,) rad/s^2


@dataclass(frozen=True)
class Finger:
    """A gripper's finger joint and its positions (rad or m) open and closed."""

    joint: str
    open: float
    closed: float


@dataclass
class ArmModel:
    """An arm with every default derived: see the module docstring. ``file`` is the arm file (or
    None for one built in code), ``source`` where its URDF comes from (for ``gesturefsm arms``)."""

    name: str
    urdf: Urdf
    end_effector: str
    tool: str
    tool_length: float
    tool_axis: str
    joint_names: tuple[str, ...]
    limits: JointLimits
    fingers: tuple[Finger, ...] = ()
    home: np.ndarray | None = None  # given by the arm file; None: derived (gesturefsm.robot.armfit)
    base_xyz: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))
    packages: dict[str, Path] = field(default_factory=dict)
    scene_scale: float | None = None  # how much the shipped scenes are scaled; None: by reach (armfit)
    description: str = ""
    source: str = ""
    file: str | None = None

    @property
    def dof(self) -> int:
        """How many joints the chain has."""
        return len(self.joint_names)

    @property
    def urdf_path(self) -> Path:
        """The original URDF file."""
        return self.urdf.path

    def tool_offset(self) -> tuple[np.ndarray, np.ndarray]:
        """The tool tip in the end effector's frame: its position (m) and rpy (rad), the tool link's
        z axis along :attr:`tool_axis`."""
        axis = np.array(TOOL_AXES[self.tool_axis], float)
        rpy = {
            "z": (0, 0, 0),
            "-z": (np.pi, 0, 0),
            "x": (0, np.pi / 2, 0),
            "-x": (0, -np.pi / 2, 0),
            "y": (-np.pi / 2, 0, 0),
            "-y": (np.pi / 2, 0, 0),
        }[self.tool_axis]
        return axis * self.tool_length, np.array(rpy, float)

    @cached_property
    def urdf_text(self) -> str:
        """The URDF that pybullet and pytorch-kinematics load (see the module docstring)."""
        text = self.urdf.text
        base = self.urdf.path.parent

        def absolute(m: re.Match) -> str:
            found = resolve_mesh(m.group(2), self.urdf.path, self.packages)
            return f"{m.group(1)}{found if found is not None else (base / m.group(2))}{m.group(3)}"

        # only <mesh filename=...>: a gazebo <plugin filename=...> is not a file
        text = re.sub(r'(<mesh\b[^>]*?\bfilename=")([^"]+)(")', absolute, text)
        xyz, rpy = self.tool_offset()
        r = self.tool_length
        tool = f"""
  <joint name="{TOOL_LINK}_joint" type="fixed">
    <parent link="{self.end_effector}"/>
    <child link="{TOOL_LINK}"/>
    <origin xyz="{xyz[0]:.6f} {xyz[1]:.6f} {xyz[2]:.6f}" rpy="{rpy[0]:.6f} {rpy[1]:.6f} {rpy[2]:.6f}"/>
  </joint>
  <link name="{TOOL_LINK}">
    <inertial><origin xyz="0 0 {-r / 2:.4f}"/><mass value="0.1"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>"""
        if self.tool == "suction" and r > 0.005:
            tool += f"""
    <visual><origin xyz="0 0 {-r / 2:.4f}"/>
      <geometry><cylinder radius="0.015" length="{r:.4f}"/></geometry>
      <material name="gesturefsm_grey"><color rgba="0.3 0.3 0.3 1.0"/></material></visual>
    <collision><origin xyz="0 0 {-r / 2:.4f}"/>
      <geometry><cylinder radius="0.015" length="{r:.4f}"/></geometry></collision>"""
        tool += "\n  </link>\n"
        bx, brpy = self.base_xyz, self.base_rpy
        mount = f"""
  <link name="{MOUNT_LINK}"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="{MOUNT_LINK}_joint" type="fixed">
    <parent link="{MOUNT_LINK}"/>
    <child link="{self.urdf.root}"/>
    <origin xyz="{bx[0]:.6f} {bx[1]:.6f} {bx[2]:.6f}" rpy="{brpy[0]:.6f} {brpy[1]:.6f} {brpy[2]:.6f}"/>
  </joint>
"""
        # the mount goes first: pybullet takes the first link that is no joint's child as the base
        m = re.search(r"<robot\b[^>]*>", text)
        if m is None:  # read_urdf found a <robot>: its tag is there
            raise ValueError(f"{self.urdf.path}: no <robot> tag")
        text = text[: m.end()] + mount + text[m.end() :]
        i = text.rfind("</robot>")
        return text[:i] + tool + text[i:]

    @cached_property
    def kinematic_text(self) -> str:
        """The chain alone as URDF (links, the joints with their origins, axes and limits, the
        mount and the tool; no meshes, transmissions or plugins) for pytorch-kinematics, whose
        parser refuses what it does not model (an xArm's ``<transmission>``)."""
        f = lambda v: " ".join(f"{x:.9g}" for x in v)
        out = [f'<robot name="{self.name}">', f'<link name="{MOUNT_LINK}"/>', f'<link name="{TOOL_LINK}"/>']
        out += [f'<link name="{name}"/>' for name in self.urdf.links]
        xyz, rpy = self.tool_offset()
        joints = [
            (f"{MOUNT_LINK}_joint", "fixed", MOUNT_LINK, self.urdf.root, self.base_xyz, self.base_rpy, None, None),
            (f"{TOOL_LINK}_joint", "fixed", self.end_effector, TOOL_LINK, xyz, rpy, None, None),
        ]
        for j in self.urdf.joints.values():
            kind = j.type if j.type in ("revolute", "continuous", "prismatic", "fixed") else "fixed"
            lim = (j.lower if j.lower is not None else -np.pi, j.upper if j.upper is not None else np.pi)
            joints.append((j.name, kind, j.parent, j.child, j.xyz, j.rpy, j.axis, lim))
        for name, kind, parent, child, o, r, axis, lim in joints:
            body = f'<parent link="{parent}"/><child link="{child}"/><origin xyz="{f(o)}" rpy="{f(r)}"/>'
            if kind != "fixed":
                body += (
                    f'<axis xyz="{f(axis)}"/><limit lower="{lim[0]:.9g}" upper="{lim[1]:.9g}" effort="1" velocity="1"/>'
                )
            out.append(f'<joint name="{name}" type="{kind}">{body}</joint>')
        out.append("</robot>")
        return "\n".join(out)

    def urdf_file(self) -> str:
        """:attr:`urdf_text` written to a file (by its content, so every process writes the same
        name), for pybullet, which loads files."""
        text = self.urdf_text
        digest = hashlib.sha256(text.encode()).hexdigest()[:16]
        d = Path(tempfile.gettempdir()) / "gesturefsm_urdf"
        d.mkdir(exist_ok=True)
        path = d / f"{self.name}_{digest}.urdf"
        if not path.exists():
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(text)
            tmp.replace(path)
        return str(path)
