"""The robot we simulate: pybullet_data's ``kuka_iiwa/model.urdf`` plus a suction tool.

Glossary: ``q`` joint angles ``(7,)`` in rad, in URDF order (joint_1 .. joint_7);
frames are named ``T_<parent>_<child>`` (4x4 homogeneous, metres); quaternions
in pybullet's ``xyzw`` order unless a name says ``wxyz``. The base frame is the
iiwa's ``lbr_iiwa_link_0``: z up, x forward.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

JOINT_NAMES = tuple(f"lbr_iiwa_joint_{i}" for i in range(1, 8))
TOOL_LINK = "suction_tool"
TOOL_LENGTH = 0.06  # flange to suction cup tip, m
FLANGE_Z = 0.045  # link 7 origin to its flange face in this URDF, m


def base_urdf_path() -> Path:
    """The path of pybullet_data's ``kuka_iiwa/model.urdf``."""
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"


@lru_cache(maxsize=4)
def urdf_with_tool(tool_length: float = TOOL_LENGTH) -> str:
    """The iiwa URDF with a suction tool link on link 7 (as thesis 5.3 adds ``eef_link``)."""
    text = base_urdf_path().read_text()
    z = FLANGE_Z + tool_length
    tool = f"""
  <joint name="suction_tool_joint" type="fixed">
    <parent link="lbr_iiwa_link_7"/>
    <child link="{TOOL_LINK}"/>
    <origin xyz="0 0 {z:.4f}" rpy="0 0 0"/>
  </joint>
  <link name="{TOOL_LINK}">
    <inertial><origin xyz="0 0 {-tool_length / 2:.4f}"/><mass value="0.1"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><origin xyz="0 0 {-tool_length / 2:.4f}"/>
      <geometry><cylinder radius="0.015" length="{tool_length:.4f}"/></geometry>
      <material name="Grey"><color rgba="0.3 0.3 0.3 1.0"/></material></visual>
    <collision><origin xyz="0 0 {-tool_length / 2:.4f}"/>
      <geometry><cylinder radius="0.015" length="{tool_length:.4f}"/></geometry></collision>
  </link>
"""
    return text.replace("</robot>", tool + "</robot>")


@lru_cache(maxsize=4)
def urdf_file_with_tool(tool_length: float = TOOL_LENGTH) -> str:
    """The same URDF written next to the original, so pybullet finds its meshes."""
    import tempfile

    d = Path(tempfile.gettempdir()) / "gesturefsm_urdf"
    d.mkdir(exist_ok=True)
    path = d / f"iiwa_tool_{tool_length:.4f}.urdf"
    text = urdf_with_tool(tool_length).replace('filename="meshes/', f'filename="{base_urdf_path().parent}/meshes/')
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return str(path)


@dataclass(frozen=True)
class JointLimits:
    """The arm's limits, one value a joint: position (rad), velocity (rad/s), acceleration (rad/s^2)."""

    lower: np.ndarray  # (7,) rad
    upper: np.ndarray  # (7,) rad
    velocity: np.ndarray  # (7,) rad/s used by our controller (below the URDF's 10 rad/s)
    acceleration: np.ndarray  # (7,) rad/s^2


def joint_limits(velocity: float = 1.5, acceleration: float = 8.0) -> JointLimits:
    """Position limits from the URDF; velocity and acceleration limits of our controller."""
    import re

    text = base_urdf_path().read_text()
    lims = re.findall(r'<limit[^>]*lower="([-\d.e]+)"[^>]*upper="([-\d.e]+)"', text)
    lo = np.array([float(a) for a, _ in lims[:7]])
    hi = np.array([float(b) for _, b in lims[:7]])
    return JointLimits(lo, hi, np.full(7, velocity), np.full(7, acceleration))


HOME_Q = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0])
