"""Arm files, and the shipped arms by name: a URDF plus three facts becomes an
:class:`~gesturefsm.robot.model.ArmModel`.

An arm file needs three keys beside its URDF::

    urdf: my_arm_description/urdf/my_arm.urdf   # relative to this file
    end_effector: tool0                        # the link the tool is mounted on
    tool: suction                              # suction | gripper | none

Every other key overrides a default that is otherwise derived (docs/reference/arm-file.md has
them all): ``tool_length`` and ``tool_axis``, ``home``, ``fingers``, ``max_joint_speed``,
``base``, ``packages``, ``scene_scale``. ``urdf:`` may also name a file inside a data package
by prefix: ``pybullet_data:franka_panda/panda.urdf`` (installed with pybullet) or
``example-robot-data:ur_description/urdf/ur5_robot.urdf`` (the ``arms`` extra).

:data:`ARMS` holds the shipped arms (``gesturefsm/shipped/arms/*.yaml``); :func:`load_arm` takes
a shipped name or an arm file, and every fault (a missing extra, a URDF that does not parse, an
unknown link, a mesh not found, limits that are not sane) is one ``file:line: message``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.registry import Registry, did_you_mean
from gesturefsm.robot.model import TOOL_AXES, TOOLS, ArmModel, Finger, JointLimits, ACCELERATION
from gesturefsm.robot.urdf import Urdf, missing_meshes, read_urdf
from gesturefsm.safety_limits import JOINT_SPEED
from gesturefsm.yamlio import Doc, load_yaml, short

DEFAULT_ARM = "iiwa"
KEYS = (
    "version",
    "name",
    "description",
    "urdf",
    "end_effector",
    "tool",
    "tool_length",
    "tool_axis",
    "home",
    "fingers",
    "max_joint_speed",
    "base",
    "packages",
    "scene_scale",
)
TOOL_LENGTH = {"suction": 0.06, "gripper": 0.0, "none": 0.0}  # m past the end effector, by default
MAX_TOOL_LENGTH_M = 0.5


def _pybullet_data() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath())


def _example_robot_data() -> Path:
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ModuleNotFoundError("example-robot-data") from None
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


@dataclass(frozen=True)
class UrdfSource:
    """A data package URDFs can be named in (``PREFIX:path``): where it is, and the extra that
    installs it (None: the core install has it)."""

    locate: Callable[[], Path]
    extra: str | None
    what: str


URDF_SOURCES = {
    "pybullet_data": UrdfSource(_pybullet_data, None, "pybullet_data (installed with pybullet)"),
    "example-robot-data": UrdfSource(_example_robot_data, "arms", "example-robot-data (the arms extra)"),
}


@dataclass(frozen=True)
class ShippedArm:
    """A shipped arm: its arm file and the data package its URDF is in (None: a file of its own)."""

    name: str
    path: Path
    source: str | None
    description: str

    @property
    def extra(self) -> str | None:
        """The extra that installs its URDF (None: the core install has it)."""
        return URDF_SOURCES[self.source].extra if self.source else None

    @property
    def available(self) -> bool:
        """True when its URDF's package is installed."""
        if self.source is None:
            return True
        try:
            return URDF_SOURCES[self.source].locate().is_dir()
        except ModuleNotFoundError:
            return False


def _prefix(urdf: str) -> str | None:
    head, sep, _ = urdf.partition(":")
    return head if sep and head in URDF_SOURCES else None


def shipped_arms() -> Registry[ShippedArm]:
    """Every arm by name: the arm files in ``gesturefsm/shipped/arms/``, then those plugins name
    in the entry points of ``gesturefsm.arms`` (``"module:attr"``, the attribute an arm file's path)."""
    return _shipped()


def _arm_entry(name: str, path: str | Path) -> ShippedArm:
    """The arm an arm file is, under ``name``: its URDF's data package and its description read."""
    path = Path(path)
    data = load_yaml(path) if path.is_file() else None
    if not isinstance(data, dict):
        raise ConfigError("not an arm file (a mapping with urdf, end_effector and tool)", str(path))
    return ShippedArm(name, path, _prefix(str(data.get("urdf", ""))), str(data.get("description", "")))


@lru_cache(maxsize=1)
def _shipped() -> Registry[ShippedArm]:
    from gesturefsm import shipped

    reg: Registry[ShippedArm] = Registry(
        "arm", "gesturefsm.arms", lambda obj, entry: obj if isinstance(obj, ShippedArm) else _arm_entry(entry.name, obj)
    )
    for path in sorted((shipped.folder() / "arms").glob("*.yaml")):
        reg.register(path.stem, _arm_entry(path.stem, path), origin="gesturefsm")
    return reg


def arm_path(value: str) -> Path:
    """The arm file ``value`` names: a shipped arm's name, else the file itself; an unknown name
    is a :class:`ConfigError` with the closest shipped arm."""
    arms = shipped_arms()
    if value in arms:
        return arms.get(value).path
    p = Path(value)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ConfigError("no such arm file", value)
        return p
    raise ConfigError(arms.unknown_message(value) + ", or an arm file (.yaml)")


def load_arm(value: str | Path | None = None) -> ArmModel:
    """The arm a shipped name or an arm file names (None: the default arm, the iiwa)."""
    path = arm_path(str(value) if value is not None else DEFAULT_ARM)
    st = path.stat()
    return _load(str(path.resolve()), st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=32)
def _load(path: str, mtime_ns: int, size: int) -> ArmModel:
    return parse_arm(load_yaml(path), path)


def urdf_of(d: Doc) -> tuple[Path, str]:
    """The URDF file an arm file's ``urdf:`` names, and where it comes from."""
    value = d.string("urdf", required=True)
    prefix = _prefix(value)
    if prefix is not None:
        src = URDF_SOURCES[prefix]
        try:
            root = src.locate()
        except ModuleNotFoundError:
            raise d.error(
                f"urdf: {value!r} is in {src.what}, which is not installed: pip install 'gesturefsm[{src.extra}]'",
                "urdf",
            ) from None
        path, where = root / value.partition(":")[2], prefix
    else:
        path = Path(value) if Path(value).is_absolute() else Path(d.file).parent / value
        where = str(path)
    if not path.is_file():
        raise d.error(f"urdf: no such file {str(path)!r}", "urdf")
    return path, where


def _fingers(d: Doc, urdf: Urdf, chain_joints: list, tip: str) -> tuple[Finger, ...]:
    """A gripper's finger joints: the arm file's, else the movable joints that hang off the
    links past the chain's last joint (the hand), open and closed at their limits."""
    on_chain = {j.name for j in chain_joints}
    last = max((k for k, j in enumerate(chain_joints) if j.movable), default=-1)
    hand_links = {chain_joints[k].child for k in range(last, len(chain_joints))} if last >= 0 else {urdf.root}
    if d.has("fingers"):
        fd = d.sub("fingers")
        out = []
        for name in fd.keys():
            if name not in urdf.joints:
                raise fd.error(f"fingers: no joint {name!r} in the URDF{did_you_mean(name, urdf.joints)}", name)
            j = urdf.joints[name]
            if not j.movable or name in on_chain:
                raise fd.error(f"fingers: {name!r} is {'on the arm chain' if name in on_chain else 'fixed'}", name)
            f = fd.sub(name, f"fingers.{name}")
            f.check_keys(["open", "closed"])
            lo, hi = j.lower if j.lower is not None else -math.pi, j.upper if j.upper is not None else math.pi
            out.append(
                Finger(
                    name,
                    f.number("open", required=True, min=lo, max=hi),
                    f.number("closed", required=True, min=lo, max=hi),
                )
            )
        return tuple(out)
    found = []
    for j in urdf.joints.values():
        if j.movable and j.name not in on_chain and j.parent in hand_links and j.lower is not None:
            closed, opened = (j.lower, j.upper) if abs(j.lower) <= abs(j.upper) else (j.upper, j.lower)
            found.append(Finger(j.name, opened, closed))
    if not found:
        raise d.error(
            f"tool: gripper, but no finger joint hangs off the hand (the links after the chain's last joint, "
            f"up to {tip!r}); name them under fingers:",
            "tool",
        )
    return tuple(found)


@content_errors(file_arg=1)
def parse_arm(data, file: str) -> ArmModel:
    """An :class:`ArmModel` from an arm file's YAML data; every fault a :class:`ConfigError` at
    its line, of the arm file or of its URDF."""
    d = Doc(data, file, "arm", 1)
    d.check_keys(KEYS)
    d.check_version(1)
    path, source = urdf_of(d)
    urdf = read_urdf(path)
    packages = {}
    if d.has("packages"):
        pd = d.sub("packages")
        for name in pd.keys():
            v = pd.get(name)
            if not isinstance(v, str):
                raise pd.error(f"packages.{name} must be a folder, got {short(v)}", name)
            folder = Path(v) if Path(v).is_absolute() else Path(file).parent / v
            if not folder.is_dir():
                raise pd.error(f"packages.{name}: no such folder {str(folder)!r}", name)
            packages[name] = folder
    tip = d.string("end_effector", required=True)
    if tip not in urdf.links:
        raise d.error(
            f"end_effector: no link {tip!r} in {path.name}{did_you_mean(tip, urdf.links)} (links: {', '.join(urdf.links)})",
            "end_effector",
        )
    root = urdf.root  # one root, or an error naming them
    chain = urdf.chain(tip)
    movable = [j for j in chain if j.movable]
    if not movable:
        raise d.error(f"end_effector: no movable joint between the root {root!r} and {tip!r}", "end_effector")
    for j in movable:
        if j.type == "prismatic":
            raise ConfigError(
                f"joint {j.name!r} on the chain to {tip!r} is prismatic: the IK drives revolute chains only",
                str(path),
                j.line,
            )
    tool = d.string("tool", required=True, choices=TOOLS)
    cap = d.number("max_joint_speed", JOINT_SPEED.default, min=JOINT_SPEED.lo, max=JOINT_SPEED.hi)
    lower, upper, vel = [], [], []
    for j in movable:
        lo = j.lower if j.lower is not None and j.type != "continuous" else -math.pi
        hi = j.upper if j.upper is not None and j.type != "continuous" else math.pi
        if hi - lo < 1e-6:
            raise ConfigError(f"joint {j.name!r}: its limits [{lo:g}, {hi:g}] leave it no motion", str(path), j.line)
        if j.velocity is not None and j.velocity <= 0:
            raise ConfigError(f"joint {j.name!r}: its velocity limit {j.velocity:g} is not positive", str(path), j.line)
        lower.append(lo)
        upper.append(hi)
        vel.append(min(cap, j.velocity) if j.velocity else cap)
    n = len(movable)
    limits = JointLimits(np.array(lower), np.array(upper), np.array(vel), np.full(n, ACCELERATION))
    home = None
    if d.has("home"):
        h = d.get("home")
        if (
            not isinstance(h, list)
            or len(h) != n
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in h)
        ):
            raise d.error(
                f"home must be a list of {n} numbers (one a joint: {', '.join(j.name for j in movable)})", "home"
            )
        home = np.array(h, float)
        bad = np.flatnonzero((home < limits.lower) | (home > limits.upper) | ~np.isfinite(home))
        if len(bad):
            k = int(bad[0])
            raise d.error(
                f"home: joint {movable[k].name!r} at {home[k]:g} is outside its limits [{limits.lower[k]:g}, {limits.upper[k]:g}]",
                "home",
            )
    base = {"xyz": np.zeros(3), "rpy": np.zeros(3)}
    if d.has("base"):
        bd = d.sub("base")
        bd.check_keys(list(base))
        for key in base:
            v = bd.get(key, [0, 0, 0])
            if (
                not isinstance(v, list)
                or len(v) != 3
                or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in v)
            ):
                raise bd.error(f"base.{key} must be 3 numbers, got {short(v)}", key)
            arr = np.array(v, float)
            if not np.isfinite(arr).all() or (key == "xyz" and np.abs(arr).max() > 2.0):
                raise bd.error(
                    f"base.{key} must be finite{' and within 2 m' if key == 'xyz' else ''}, got {short(v)}", key
                )
            base[key] = arr
    fingers = _fingers(d, urdf, chain, tip) if tool == "gripper" else ()
    missing = missing_meshes(urdf, packages)
    if missing:
        m = missing[0]
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise ConfigError(
            f"mesh {m.filename!r} not found{more}: looked beside and above the URDF, in ROS_PACKAGE_PATH and the "
            f"arm file's packages:",
            str(path),
            m.line,
        )
    model = ArmModel(
        name=d.string("name", Path(file).stem),
        urdf=urdf,
        end_effector=tip,
        tool=tool,
        tool_length=d.number("tool_length", TOOL_LENGTH[tool], min=0.0, max=MAX_TOOL_LENGTH_M),
        tool_axis=d.string("tool_axis", "z", choices=TOOL_AXES),
        joint_names=tuple(j.name for j in movable),
        limits=limits,
        fingers=fingers,
        home=home,
        base_xyz=base["xyz"],
        base_rpy=base["rpy"],
        packages=packages,
        scene_scale=d.number("scene_scale", None, min=0.05, max=5.0),
        description=d.string("description", ""),
        source=source,
        file=file,
    )
    return model


def default_arm() -> ArmModel:
    """The shipped default arm, the iiwa."""
    return load_arm(None)


def joint_limits(arm: ArmModel | None = None) -> JointLimits:
    """``arm``'s joint limits (the default arm's when None)."""
    return (arm or default_arm()).limits
