"""Scenes in YAML (``scenes/*.yaml``): the table, objects with their action points, named poses.

Positions are in the robot base frame (m), z up, the table top at z = 0.
Every object has an action point (grasp point of a box, handle of a socket, top
of a button) and a zone radius: the tool acts on the object only inside it.

A scene is laid out for the default arm (the iiwa) and fitted to the arm it is loaded for:
every length is scaled by :func:`gesturefsm.robot.armfit.scene_scale` (1 for the iiwa), unless
the scene says ``fit: none`` (laid out for its own arm, used as written).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.robot.mapping import WorkspaceMapping, parse_mapping
from gesturefsm.yamlio import Doc, UniqueNames, load_yaml, short

VERSION = 1
AXES = {"x": (1, 0, 0), "-x": (-1, 0, 0), "y": (0, 1, 0), "-y": (0, -1, 0)}
BUTTON_HOUSING_H = 0.04  # m
BUTTON_CAP_H = 0.02
# Bounds on what a scene may say, so that `check` refuses at its line what `run` could not use: a
# drawer of 1e308 m made the operator's step durations NaN. The arm reaches 0.8 m; a table-top
# scene ten times that, and objects the size of a room, are still far beyond any real one.
MAX_DISTANCE_M = 10.0  # |coordinate| of any position, from the robot base
MAX_SIZE_M = 5.0  # any edge of the table, a box, a drawer, a region
MAX_MASS_KG = 50.0  # a box
MAX_ZONE_M = 1.0  # an action zone's radius
MAX_TRAVEL_M = 1.0  # a drawer's sockets


def _vec(doc: Doc, key: str, n: int = 3, default=None, positive: bool = False) -> np.ndarray:
    """The ``n`` numbers at ``key``: a position within :data:`MAX_DISTANCE_M` of the base, or with
    ``positive`` a size within (0, :data:`MAX_SIZE_M`]; anything else is an error at its line."""
    v = doc.get(key, default)
    if v is None:
        raise doc.error(f"{doc.what}: missing field {key!r}")
    if (
        not isinstance(v, list)
        or len(v) != n
        or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in v)
    ):
        raise doc.error(f"{doc.what}.{key} must be a list of {n} numbers, got {short(v)}", key)
    arr = np.array(v, dtype=float)
    if not np.isfinite(arr).all():
        raise doc.error(f"{doc.what}.{key} must be finite, got {short(v)}", key)
    if positive and (arr <= 0).any():
        raise doc.error(f"{doc.what}.{key} must be positive, got {short(v)}", key)
    if positive and (arr > MAX_SIZE_M).any():
        raise doc.error(f"{doc.what}.{key} must be at most {MAX_SIZE_M:g} m, got {short(v)}", key)
    if not positive and (np.abs(arr) > MAX_DISTANCE_M).any():
        raise doc.error(f"{doc.what}.{key} must be within {MAX_DISTANCE_M:g} m of the robot base, got {short(v)}", key)
    return arr


@dataclass
class Region:
    """An axis-aligned box in the base frame: centre and size (m)."""

    center: np.ndarray
    size: np.ndarray

    def contains(self, p: np.ndarray, margin: float = 0.0) -> bool:
        """True when ``p`` (m) lies inside, within ``margin`` (m)."""
        return bool(np.all(np.abs(np.asarray(p) - self.center) <= self.size / 2 + margin))


@dataclass
class Box:
    """A box to pick: size, start position and mass (m, kg), action zone radius (m), optional goal region."""

    name: str
    size: np.ndarray
    position: np.ndarray
    mass: float
    zone: float
    goal: Region | None

    @property
    def action_point(self) -> np.ndarray:
        """The centre of the box's top face (m, base frame) at its scene position."""
        return self.position + np.array([0, 0, self.size[2] / 2])


@dataclass
class Drawer:
    """A drawer: front face position, shell size (m), slide-out axis, sockets and their travel (m),
    action zone radius (m)."""

    name: str
    position: np.ndarray  # centre of the shell's front face, bottom edge at position z
    size: np.ndarray  # shell outer size (depth, width, height)
    axis: str  # the direction the sockets slide out
    sockets: int
    travel: float
    zone: float

    @property
    def axis_vec(self) -> np.ndarray:
        """The unit vector (3,) the sockets slide out along."""
        return np.array(AXES[self.axis], float)

    def socket_height(self) -> float:
        """The height of one socket (m)."""
        return self.size[2] / self.sockets

    def handle_point(self, k: int, opening: float = 0.0) -> np.ndarray:
        """The action point of socket ``k`` (0 = bottom) opened by ``opening`` metres."""
        h = self.socket_height()
        return self.position + self.axis_vec * (0.02 + opening) + np.array([0, 0, h * (k + 0.5)])


@dataclass
class Button:
    """A push button on the table: housing position, cap travel, action zone radius and size (m)."""

    name: str
    position: np.ndarray  # housing bottom centre on the table
    travel: float
    zone: float
    size: float = 0.06

    @property
    def action_point(self) -> np.ndarray:
        """The top of the button's cap, unpressed (m, base frame)."""
        return self.position + np.array([0, 0, BUTTON_HOUSING_H + BUTTON_CAP_H])


@dataclass
class Scene:
    """A scene: the table, its boxes, drawers and buttons, named poses (m), the workspace mapping
    and the robot backend."""

    path: str
    table: Region
    boxes: list[Box] = field(default_factory=list)
    drawers: list[Drawer] = field(default_factory=list)
    buttons: list[Button] = field(default_factory=list)
    poses: dict[str, np.ndarray] = field(default_factory=dict)  # name -> position (3,)
    mapping: WorkspaceMapping = field(default_factory=WorkspaceMapping)
    robot: object | None = None  # robotspec.RobotSpec: which robot backend (None: the sim)
    arm: object | None = None  # model.ArmModel: the arm it was fitted to (None: the default arm)
    scale: float = 1.0  # how much its file's lengths were scaled to fit that arm

    def objects(self) -> dict[str, object]:
        """Every object (boxes, drawers, buttons) by name."""
        return {o.name: o for o in [*self.boxes, *self.drawers, *self.buttons]}


@content_errors(file_arg=1)
def parse_scene(data, file: str, arm=None) -> Scene:
    """A :class:`Scene` from YAML data, fitted to ``arm`` (see the module docstring); a bad field
    is a :class:`ConfigError` naming ``file`` and line."""
    top = Doc(data, file, "scene", 1)
    top.check_keys(
        ["version", "description", "table", "boxes", "drawers", "buttons", "poses", "mapping", "robot", "fit"]
    )
    fit = top.string("fit", "reach", choices=("reach", "none"))
    top.check_version(VERSION)
    t = (
        top.sub("table")
        if top.has("table")
        else Doc({"size": [0.8, 1.2, 0.04], "center": [0.6, 0, -0.02]}, file, "table", 1)
    )
    t.check_keys(["center", "size"])
    table = Region(_vec(t, "center"), _vec(t, "size", positive=True))
    named = UniqueNames("object").claim

    boxes = []
    for item in top.list("boxes"):
        d = Doc(item, file, "box", top.line)
        name = named(d)
        d.check_keys(["name", "size", "position", "mass", "zone", "goal"])
        goal = None
        if d.has("goal"):
            g = d.sub("goal", f"{d.what}.goal")
            g.check_keys(["center", "size"])
            goal = Region(_vec(g, "center"), _vec(g, "size", positive=True))
        boxes.append(
            Box(
                name,
                _vec(d, "size", default=[0.05, 0.05, 0.05], positive=True),
                _vec(d, "position"),
                d.number("mass", 0.2, min=0.001, max=MAX_MASS_KG),
                d.number("zone", 0.03, min=0.001, max=MAX_ZONE_M),
                goal,
            )
        )
    drawers = []
    for item in top.list("drawers"):
        d = Doc(item, file, "drawer", top.line)
        name = named(d)
        d.check_keys(["name", "position", "size", "axis", "sockets", "travel", "zone"])
        sockets = d.number("sockets", 3, min=1, max=6)
        if sockets != int(sockets):
            raise d.error(f"{d.what}.sockets must be a whole number, got {sockets}")
        size = _vec(d, "size", default=[0.3, 0.3, 0.3], positive=True)
        travel = d.number("travel", 0.2, min=0.01, max=MAX_TRAVEL_M)
        if travel > size[0] * 0.9:
            raise d.error(f"{d.what}.travel {travel} m is more than the drawer is deep ({size[0]} m)")
        drawers.append(
            Drawer(
                name,
                _vec(d, "position"),
                size,
                d.string("axis", "-x", choices=AXES),
                int(sockets),
                travel,
                d.number("zone", 0.04, min=0.001, max=MAX_ZONE_M),
            )
        )
    buttons = []
    for item in top.list("buttons"):
        d = Doc(item, file, "button", top.line)
        name = named(d)
        d.check_keys(["name", "position", "travel", "zone"])
        buttons.append(
            Button(
                name,
                _vec(d, "position"),
                d.number("travel", 0.012, min=0.002, max=0.03),
                d.number("zone", 0.03, min=0.001, max=MAX_ZONE_M),
            )
        )
    poses = {}
    if top.has("poses"):
        pd = top.sub("poses")
        for k in pd.keys():
            poses[k] = _vec(pd, k)
    mapping = parse_mapping(top.get("mapping"), file, top.line) if top.has("mapping") else WorkspaceMapping()
    robot = None
    if top.has("robot"):
        from gesturefsm.robot.robotspec import parse_robot

        robot = parse_robot(top.get("robot"), file, top.line_of("robot"), "scene.robot")
        if arm is None and robot.arm is not None:  # the scene's robot names its arm
            from gesturefsm.robot.armfile import load_arm

            arm = load_arm(robot.arm)
    scene = Scene(file, table, boxes, drawers, buttons, poses, mapping, robot, arm)
    if fit == "reach" and arm is not None:
        from gesturefsm.robot.armfit import scene_scale

        k = scene_scale(arm)
        if k != 1.0:
            scene = scaled(scene, k)
    return scene


def scaled(scene: Scene, k: float) -> Scene:
    """``scene`` with every length multiplied by ``k`` about the base: positions, sizes, zones,
    travel, poses, the workspaces and the hand's mapping scale (masses and the hand's own
    interaction box stay)."""
    from dataclasses import replace

    reg = lambda r: None if r is None else Region(r.center * k, r.size * k)
    spaces = {
        name: replace(w, start=w.start * k, box_start=w.box_start * k, box_size=w.box_size * k)
        for name, w in scene.mapping.workspaces.items()
    }
    return replace(
        scene,
        table=reg(scene.table),
        boxes=[
            replace(b, size=b.size * k, position=b.position * k, zone=b.zone * k, goal=reg(b.goal)) for b in scene.boxes
        ],
        drawers=[
            replace(d, position=d.position * k, size=d.size * k, travel=d.travel * k, zone=d.zone * k)
            for d in scene.drawers
        ],
        buttons=[replace(b, position=b.position * k, zone=b.zone * k, size=b.size * k) for b in scene.buttons],
        poses={name: v * k for name, v in scene.poses.items()},
        mapping=replace(scene.mapping, workspaces=spaces, scale=scene.mapping.scale * k),
        scale=scene.scale * k,
    )


@content_errors()
def load_scene(path: str | Path, arm=None) -> Scene:
    """The scene in a YAML file, fitted to ``arm`` (a :class:`~gesturefsm.robot.model.ArmModel`;
    None: the default arm, as written); a missing or bad file is a :class:`ConfigError`."""
    path = shipped.resolve(path)
    if not path.exists():
        raise ConfigError("no such scene file", str(path))
    return parse_scene(load_yaml(path), str(path), arm)
