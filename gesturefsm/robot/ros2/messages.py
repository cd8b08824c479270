"""ROS 2 messages in CDR (rosbags' typestore) and the Zenoh keys they travel on.

Every decoder validates what it reads and raises :class:`BadMessage` with the
reason; callers count those and never act on them. Key conventions:

- ``ros2dds`` (zenoh-bridge-ros2dds): the topic name without its leading ``/``,
  after the bridge's namespace if it has one: ``/lbr/joint_states`` ->
  ``lbr/joint_states``. The ROS domain is the bridge's own setting.
- ``rmw_zenoh``: ``<domain>/<topic>/<DDS type name>/<RIHS01 type hash>``, e.g.
  ``0/lbr/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_...``, with the
  attachment rmw_zenoh puts on every sample (sequence, source time, publisher gid).
"""

from __future__ import annotations

import math
import os
import struct
import time
from dataclasses import dataclass

import numpy as np

from gesturefsm.robot.ros2.config import Ros2Config

JOINT_STATE = "sensor_msgs/msg/JointState"
FLOAT64_ARRAY = "std_msgs/msg/Float64MultiArray"
TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
TWIST = "geometry_msgs/msg/TwistStamped"
POSE = "geometry_msgs/msg/PoseStamped"
STRING = "std_msgs/msg/String"
STYLE_TYPES = {"position": FLOAT64_ARRAY, "trajectory": TRAJECTORY, "twist": TWIST}
CDR_HEADERS = (b"\x00\x00\x00\x00", b"\x00\x01\x00\x00")  # CDR big- and little-endian, no options


class BadMessage(ValueError):
    """A sample that is not the message it should be (cannot decode, wrong shape, not finite)."""


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def dds_type_name(typename: str) -> str:
    """``sensor_msgs/msg/JointState`` -> ``sensor_msgs::msg::dds_::JointState_``."""
    pkg, kind, name = typename.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


@dataclass
class Twist:
    """A tool twist read from a message: linear and angular (3,) vectors and the frame they are in."""

    linear: np.ndarray  # (3,) in the message's units
    angular: np.ndarray  # (3,)
    frame: str


class Codec:
    """Encodes and decodes the backend's messages; builds their keys."""

    def __init__(self, cfg: Ros2Config):
        self.cfg = cfg
        self.ts = _typestore()
        self.t = self.ts.types
        self._gid = os.urandom(16)
        self._seq = 0

    # -- keys -------------------------------------------------------------------------
    def key(self, topic: str, typename: str, subscribe: bool = False) -> str:
        """The Zenoh key of ``topic`` (a subscriber accepts any type hash under rmw_zenoh)."""
        name = topic.strip("/")
        if self.cfg.keys == "ros2dds":
            return f"{self.cfg.namespace}/{name}" if self.cfg.namespace else name
        h = "*" if subscribe else self.ts.hash_rihs01(typename)
        return f"{self.cfg.domain}/{name}/{dds_type_name(typename)}/{h}"

    def attachment(self) -> bytes | None:
        """rmw_zenoh's per-sample attachment: sequence, source time (ns), gid; None for ros2dds."""
        if self.cfg.keys != "rmw_zenoh":
            return None
        self._seq += 1
        return struct.pack("<qqB", self._seq, time.time_ns(), 16) + self._gid

    # -- generic --------------------------------------------------------------------------
    def encode(self, msg, typename: str) -> bytes:
        """``msg`` serialized as CDR bytes of ROS type ``typename``."""
        return bytes(self.ts.serialize_cdr(msg, typename))

    def decode(self, data: bytes, typename: str):
        """CDR bytes as a ``typename`` message; not a CDR sample or not decodable: :class:`BadMessage`."""
        if len(data) < 4 or data[:4] not in CDR_HEADERS:
            raise BadMessage(f"not a CDR {typename} (header {data[:4].hex() or 'missing'})")
        try:
            return self.ts.deserialize_cdr(data, typename)
        except Exception as e:  # rosbags raises SerdeError, struct.error, IndexError... on junk
            raise BadMessage(f"cannot decode as {typename}: {e}") from None

    def _header(self, frame: str = "", stamp: float | None = None):
        s = time.time() if stamp is None else stamp
        sec = int(math.floor(s))
        return self.t["std_msgs/msg/Header"](
            stamp=self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=int((s - sec) * 1e9)), frame_id=frame
        )

    def _joints_in_order(self, names, values, what: str) -> np.ndarray:
        """``values`` reordered to the configured joints (names as the message gives them)."""
        names = list(names)
        values = np.asarray(values, float)
        if len(values) != len(names):
            raise BadMessage(f"{what}: {len(names)} names but {len(values)} values")
        idx = {n: i for i, n in enumerate(names)}
        if len(idx) != len(names):  # the last copy would win: which one is the arm's?
            twice = next(n for n in names if names.count(n) > 1)
            raise BadMessage(f"{what}: joint {twice} named twice")
        missing = [j for j in self.cfg.joints if j not in idx]
        if missing:
            raise BadMessage(f"{what}: joints {', '.join(missing)} missing (got {', '.join(names) or 'none'})")
        out = values[[idx[j] for j in self.cfg.joints]]
        if not np.isfinite(out).all():
            raise BadMessage(f"{what}: values not finite")
        return out

    # -- joint state ----------------------------------------------------------------------
    def joint_state(self, q: np.ndarray, qd: np.ndarray | None = None, stamp: float | None = None) -> bytes:
        """A ``sensor_msgs/JointState`` of joints ``q`` (rad) and velocities ``qd`` (rad/s, default 0)."""
        qd = np.zeros(len(self.cfg.joints)) if qd is None else np.asarray(qd, float)
        m = self.t[JOINT_STATE](
            header=self._header("", stamp),
            name=list(self.cfg.joints),
            position=np.asarray(q, float),
            velocity=qd,
            effort=np.zeros(0),
        )
        return self.encode(m, JOINT_STATE)

    def read_joint_state(self, data: bytes) -> tuple[np.ndarray, np.ndarray | None]:
        """(q, qd or None) in the configured joint order."""
        m = self.decode(data, JOINT_STATE)
        q = self._joints_in_order(m.name, m.position, "JointState.position")
        qd = None
        if len(m.velocity) == len(m.name):
            qd = self._joints_in_order(m.name, m.velocity, "JointState.velocity")
        return q, qd

    # -- commands ---------------------------------------------------------------------------
    def position(self, q: np.ndarray) -> bytes:
        """A ``Float64MultiArray`` position command of joints ``q`` (rad)."""
        n = len(self.cfg.joints)
        dim = self.t["std_msgs/msg/MultiArrayDimension"](label="joints", size=n, stride=n)
        layout = self.t["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0)
        return self.encode(self.t[FLOAT64_ARRAY](layout=layout, data=np.asarray(q, float)), FLOAT64_ARRAY)

    def read_position(self, data: bytes) -> np.ndarray:
        """The arm's joints (rad) of a position command; wrong length or not finite: :class:`BadMessage`."""
        m = self.decode(data, FLOAT64_ARRAY)
        n = len(self.cfg.joints)
        if len(m.data) != n:
            raise BadMessage(f"Float64MultiArray: {len(m.data)} values, the arm has {n} joints")
        q = np.asarray(m.data, float)
        if not np.isfinite(q).all():
            raise BadMessage("Float64MultiArray: values not finite")
        return q

    def trajectory(self, q: np.ndarray, dt: float) -> bytes:
        """One point, reached ``dt`` from now (header stamp zero: start on receipt)."""
        sec = int(dt)
        point = self.t["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.asarray(q, float),
            velocities=np.zeros(0),
            accelerations=np.zeros(0),
            effort=np.zeros(0),
            time_from_start=self.t["builtin_interfaces/msg/Duration"](sec=sec, nanosec=int(round((dt - sec) * 1e9))),
        )
        m = self.t[TRAJECTORY](header=self._header("", 0.0), joint_names=list(self.cfg.joints), points=[point])
        return self.encode(m, TRAJECTORY)

    def read_trajectory(self, data: bytes) -> tuple[np.ndarray, float]:
        """(the first point's joints, its time_from_start in s)."""
        m = self.decode(data, TRAJECTORY)
        if not m.points:
            raise BadMessage("JointTrajectory: no points")
        p = m.points[0]
        q = self._joints_in_order(m.joint_names, p.positions, "JointTrajectory.points[0].positions")
        t = p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
        if not (0.0 <= t < 60.0):
            raise BadMessage(f"JointTrajectory: time_from_start {t} s")
        return q, t

    def twist(self, linear: np.ndarray, angular: np.ndarray, stamp: float | None = None) -> bytes:
        """A ``TwistStamped`` in the base frame of ``linear`` and ``angular`` (3,) vectors."""
        v3 = self.t["geometry_msgs/msg/Vector3"]
        tw = self.t["geometry_msgs/msg/Twist"](linear=v3(*map(float, linear)), angular=v3(*map(float, angular)))
        m = self.t[TWIST](header=self._header(self.cfg.base_frame, stamp), twist=tw)
        return self.encode(m, TWIST)

    def read_twist(self, data: bytes) -> Twist:
        """A :class:`Twist` from a ``TwistStamped``; not finite or in another frame: :class:`BadMessage`."""
        m = self.decode(data, TWIST)
        lin = np.array([m.twist.linear.x, m.twist.linear.y, m.twist.linear.z])
        ang = np.array([m.twist.angular.x, m.twist.angular.y, m.twist.angular.z])
        if not (np.isfinite(lin).all() and np.isfinite(ang).all()):
            raise BadMessage("TwistStamped: values not finite")
        if m.header.frame_id not in ("", self.cfg.base_frame):
            raise BadMessage(f"TwistStamped: frame {m.header.frame_id!r}, expected {self.cfg.base_frame!r}")
        return Twist(lin, ang, m.header.frame_id)

    def command(self, q: np.ndarray) -> bytes:
        """A joint command in the configured joint style (position or trajectory)."""
        if self.cfg.command == "trajectory":
            return self.trajectory(q, self.cfg.period)
        return self.position(q)

    # -- tool ---------------------------------------------------------------------------------
    def tool(self, on: bool) -> bytes:
        """The tool command for on or off, as the configured tool message type."""
        c = self.cfg
        if c.tool_type == "std_msgs/msg/Bool":
            return self.encode(self.t[c.tool_type](data=bool(on)), c.tool_type)
        return self.encode(self.t[c.tool_type](data=float(c.tool_on if on else c.tool_off)), c.tool_type)

    def read_tool(self, data: bytes) -> bool:
        """Whether a tool message says on (a Float64: the nearer of the on and off values)."""
        c = self.cfg
        m = self.decode(data, c.tool_type)
        if c.tool_type == "std_msgs/msg/Bool":
            return bool(m.data)
        v = float(m.data)
        if not math.isfinite(v):
            raise BadMessage("tool: value not finite")
        return abs(v - c.tool_on) < abs(v - c.tool_off)

    # -- objects, contacts -------------------------------------------------------------------------
    def pose(self, pos: np.ndarray, quat_xyzw: np.ndarray = (0, 0, 0, 1), stamp: float | None = None) -> bytes:
        """A ``PoseStamped`` in the base frame at ``pos`` (m) with orientation ``quat_xyzw``."""
        g = self.t
        p = g["geometry_msgs/msg/Pose"](
            position=g["geometry_msgs/msg/Point"](*map(float, pos)),
            orientation=g["geometry_msgs/msg/Quaternion"](*map(float, quat_xyzw)),
        )
        return self.encode(g[POSE](header=self._header(self.cfg.base_frame, stamp), pose=p), POSE)

    def read_pose(self, data: bytes) -> np.ndarray:
        """The position (3,) of a ``PoseStamped`` in the base frame; else :class:`BadMessage`."""
        m = self.decode(data, POSE)
        if m.header.frame_id != self.cfg.base_frame:
            raise BadMessage(
                f"PoseStamped: frame {m.header.frame_id!r}, expected {self.cfg.base_frame!r} "
                "(object poses must be in the robot's base frame)"
            )
        p = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
        if not np.isfinite(p).all():
            raise BadMessage("PoseStamped: position not finite")
        return p

    def text(self, text: str) -> bytes:
        """A ``String`` holding ``text`` (the sim-robot's reset request and its answer)."""
        return self.encode(self.t[STRING](data=text), STRING)

    def read_text(self, data: bytes) -> str:
        """The text of a ``String``."""
        return self.decode(data, STRING).data

    def contacts(self, pairs: list[tuple[str, str]]) -> bytes:
        """A ``String`` listing contact pairs as ``link body`` items joined by commas."""
        return self.encode(self.t[STRING](data=",".join(f"{a} {b}" for a, b in pairs)), STRING)

    def read_contacts(self, data: bytes) -> list[tuple[str, str]]:
        """The (link, body) pairs of a contacts ``String``; an item not ``link body``: :class:`BadMessage`."""
        text = self.decode(data, STRING).data
        out = []
        for item in filter(None, text.split(",")):
            parts = item.split(" ")
            if len(parts) != 2 or not all(parts):
                raise BadMessage(f"contacts: {item!r} is not 'link body'")
            out.append((parts[0], parts[1]))
        return out
