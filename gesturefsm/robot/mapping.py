"""From the hand's space to the robot's (thesis 5.5, 7.1.1).

leap (m, x right, y up, z towards the user) --eq. 7.1--> base link axes
(x_leap, -z_leap, y_leap) --eq. 7.2-7.4--> a workspace: ``M @ p + start``, scaled
by ``scale`` about the interaction box centre (the thesis scales about the
sensor, which moves the workspace when the scale changes), clamped to the
interaction box on the way in and to the workspace box on the way out.

Orientation: fixed (the workspace's default, eq. 7.5) or live: the palm's rotation
away from its neutral pose (flat, fingers forward) applied to that default.
Quaternions are ``xyzw``. The tool's z axis points out of the suction cup, so
"tool down" is (1, 0, 0, 0); the thesis's quaternions assume another tool frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.yamlio import Doc

LEAP_TO_BASE = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # eq. 7.1 (units already m)
NEUTRAL_PALM = np.column_stack(([0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]))  # direction, normal x direction, normal


@dataclass(frozen=True)
class Workspace:
    """One robot workspace: its axes, start position (m), reachable box (m) and default tool orientation."""

    name: str
    matrix: np.ndarray  # (3, 3) base-link axes -> workspace (eq. 7.2-7.4)
    start: np.ndarray  # (3,) m
    box_start: np.ndarray  # (3,) corner of the reachable box (eq. 5.15-5.19), base frame
    box_size: np.ndarray  # (3,)
    orientation: np.ndarray  # (4,) xyzw default tool orientation

    def clamp(self, p: np.ndarray) -> np.ndarray:
        """``p`` (base frame, m) clamped into the reachable box."""
        return np.minimum(np.maximum(p, self.box_start), self.box_start + self.box_size)

    def contains(self, p: np.ndarray, margin: float = 1e-6) -> bool:
        """True when ``p`` (base frame, m) lies in the reachable box, within ``margin`` (m)."""
        return bool(np.all(p >= self.box_start - margin) and np.all(p <= self.box_start + self.box_size + margin))


def _ws(name, matrix, start, box_start, box_size, quat) -> Workspace:
    return Workspace(
        name,
        np.array(matrix, float),
        np.array(start, float),
        np.array(box_start, float),
        np.array(box_size, float),
        np.array(quat, float),
    )


DEFAULT_WORKSPACES = {
    # the thesis's three (eq. 5.15-5.20, 7.2-7.4), orientations for our tool frame
    "above": _ws("above", np.eye(3), [0, 0, 0.85], [-0.35, -0.35, 0.6], [0.7, 0.7, 0.55], [0, 0, 0, 1]),
    "wall": _ws(
        "wall",
        [[0, 1, 0], [-1, 0, 0], [0, 0, 1]],
        [0.7, 0, 0.1],
        [0.4, -0.2, 0.2],
        [0.3, 0.4, 0.55],
        [0, 0.7071068, 0, 0.7071068],
    ),
    "table": _ws(
        "table", [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], [0.55, 0, -0.12], [0.3, -0.4, 0.0], [0.5, 0.8, 0.45], [1, 0, 0, 0]
    ),
}


@dataclass(frozen=True)
class WorkspaceMapping:
    """How hand positions become tool positions: the workspaces, the active one, the scale,
    whether the orientation is fixed, which hand point drives, and the Leap interaction box (m)."""

    workspaces: dict = field(default_factory=lambda: dict(DEFAULT_WORKSPACES))
    workspace: str = "table"
    scale: float = 1.0
    fixed_orientation: bool = True
    point: str = "palm"  # palm | index: which hand point drives the tool
    box_center: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.2, 0.0]))
    box_size: np.ndarray = field(default_factory=lambda: np.array([0.235, 0.235, 0.148]))

    @property
    def active(self) -> Workspace:
        """The active :class:`Workspace`."""
        return self.workspaces[self.workspace]

    def with_(self, **changes) -> "WorkspaceMapping":
        """A copy with ``changes`` applied; an unknown workspace name is a :class:`ConfigError`."""
        if "workspace" in changes and changes["workspace"] not in self.workspaces:
            raise ConfigError(f"unknown workspace {changes['workspace']!r} (known: {', '.join(self.workspaces)})")
        return replace(self, **changes)

    def clamp_leap(self, p: np.ndarray) -> np.ndarray:
        """Clamp a hand point to the Leap interaction box (5.5.1)."""
        h = self.box_size / 2
        return np.clip(p, self.box_center - h, self.box_center + h)

    def position(self, p_leap: np.ndarray) -> np.ndarray:
        """Tool position (base frame) for a hand point (Leap frame), clamped to the workspace."""
        ws = self.active
        centre = ws.matrix @ (LEAP_TO_BASE @ self.box_center) + ws.start
        rel = LEAP_TO_BASE @ (self.clamp_leap(np.asarray(p_leap, float)) - self.box_center)
        return ws.clamp(centre + self.scale * (ws.matrix @ rel))

    def displacement(self, d_leap: np.ndarray) -> np.ndarray:
        """A hand displacement (Leap frame) as a tool displacement (base frame), scaled."""
        return self.scale * (self.active.matrix @ (LEAP_TO_BASE @ np.asarray(d_leap, float)))

    def orientation(
        self, palm_direction: np.ndarray | None = None, palm_normal: np.ndarray | None = None
    ) -> np.ndarray:
        """Tool quaternion (xyzw): the default, or the palm's rotation applied to it."""
        from gesturefsm.robot.ik import matrix_to_quat_xyzw, quat_xyzw_to_matrix

        ws = self.active
        if self.fixed_orientation or palm_direction is None or palm_normal is None:
            return ws.orientation.copy()
        d = palm_direction / np.linalg.norm(palm_direction)
        n = palm_normal - (palm_normal @ d) * d
        n /= np.linalg.norm(n)
        R_palm = np.column_stack((d, np.cross(n, d), n))
        A = ws.matrix @ LEAP_TO_BASE
        rel = (A @ R_palm) @ (A @ NEUTRAL_PALM).T
        return matrix_to_quat_xyzw(rel @ quat_xyzw_to_matrix(ws.orientation))


@content_errors(file_arg=1)
def parse_mapping(data, file: str, line: int | None = None) -> WorkspaceMapping:
    """A :class:`WorkspaceMapping` from YAML data (a mapping); a bad field is a :class:`ConfigError`
    naming ``file`` and its line."""
    doc = Doc(data, file, "mapping", line)
    doc.check_keys(["workspace", "scale", "fixed_orientation", "point", "interaction_box", "workspaces"])
    spaces = dict(DEFAULT_WORKSPACES)
    if doc.has("workspaces"):
        wd = doc.sub("workspaces")
        for name in wd.keys():
            w = wd.sub(name, f"workspace {name!r}")
            w.check_keys(["matrix", "start", "box", "orientation"])
            base = spaces.get(name)
            m = np.array(w.get("matrix", base.matrix.tolist() if base else None) or [], float)
            if m.shape != (3, 3) or not np.isfinite(m).all() or not np.allclose(m @ m.T, np.eye(3), atol=1e-6):
                raise w.error(f"{w.what}.matrix must be a 3x3 rotation (rows of an orthonormal matrix)")
            start = np.array(w.get("start", base.start.tolist() if base else None) or [], float)
            if start.shape != (3,) or not np.isfinite(start).all():
                raise w.error(f"{w.what}.start must be [x, y, z] of finite numbers")
            box = w.get("box")
            if box is None and base is None:
                raise w.error(f"{w.what}: missing field 'box'")
            if box is not None:
                b = Doc(box, file, f"{w.what}.box", w.line)
                b.check_keys(["start", "size"])
                bs, bz = np.array(b.require("start"), float), np.array(b.require("size"), float)
                if bs.shape != (3,) or bz.shape != (3,) or not np.isfinite([*bs, *bz]).all() or (bz <= 0).any():
                    # a NaN box froze the arm silently: every clamp gave NaN
                    raise b.error(f"{b.what}: start and size must be [x, y, z] of finite numbers, size positive")
            else:
                bs, bz = base.box_start, base.box_size
            q = np.array(w.get("orientation", base.orientation.tolist() if base else [0, 0, 0, 1]), float)
            if q.shape != (4,) or not np.isfinite(q).all() or np.linalg.norm(q) < 1e-6:
                raise w.error(f"{w.what}.orientation must be a quaternion [x, y, z, w]")
            spaces[name] = Workspace(name, m, start, bs, bz, q / np.linalg.norm(q))
    ws = doc.string("workspace", "table")
    if ws not in spaces:
        raise doc.error(f"mapping.workspace {ws!r} is not defined (workspaces: {', '.join(spaces)})")
    mp = WorkspaceMapping(
        spaces,
        ws,
        doc.number("scale", 1.0, min=0.05, max=10.0),
        doc.boolean("fixed_orientation", True),
        doc.string("point", "palm", choices=("palm", "index")),
    )
    if doc.has("interaction_box"):
        ib = doc.sub("interaction_box", "mapping.interaction_box")
        ib.check_keys(["center", "size"])
        c, z = np.array(ib.require("center"), float), np.array(ib.require("size"), float)
        if c.shape != (3,) or z.shape != (3,) or not np.isfinite([*c, *z]).all() or (z <= 0).any():
            raise ib.error(f"{ib.what}: center and size must be [x, y, z] of finite numbers, size positive")
        mp = replace(mp, box_center=c, box_size=z)
    return mp
