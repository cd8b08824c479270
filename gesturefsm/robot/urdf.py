"""A URDF read for what driving an arm needs: its links and joints with their lines, the serial
chain from the root to a link, and its mesh files found the way ROS finds them.

Only what the loaders need is read: ``<link>`` and ``<joint>`` elements that are children of
``<robot>`` (a ``<transmission>`` or ``<gazebo>`` block has ``<joint>`` elements of its own, and a
``<plugin filename=...>`` is not a mesh). Every element keeps its line, so a broken file, an
unknown link or a missing mesh is one ``file:line: message``.

``package://NAME/rest`` resolves as ROS users expect: a folder named NAME that is, or sits
beside, the URDF's folder or one of its parents; then each folder of ``ROS_PACKAGE_PATH`` (NAME
directly inside it, or one level down); then the arm file's ``packages:`` map (NAME -> folder).
"""

from __future__ import annotations

import math
import os
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.registry import did_you_mean

MAX_URDF_BYTES = 16 * 2**20  # the largest description packages' URDFs are a few hundred kB
MOVABLE = ("revolute", "continuous", "prismatic")
JOINT_TYPES = (*MOVABLE, "fixed", "floating", "planar")


@dataclass
class Element:
    """One XML element: its tag, attributes, children and the line it starts on."""

    tag: str
    attrib: dict
    line: int
    children: list["Element"] = field(default_factory=list)

    def find(self, tag: str) -> "Element | None":
        """The first child with ``tag``, or None."""
        return next((c for c in self.children if c.tag == tag), None)

    def iter(self, tag: str):
        """Every element below this one (and this one) with ``tag``, in document order."""
        if self.tag == tag:
            yield self
        for c in self.children:
            yield from c.iter(tag)


@dataclass
class Joint:
    """A URDF joint: type, parent and child links, origin (xyz, rpy), axis and limits (None where
    the URDF gives none), and its line."""

    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray
    lower: float | None
    upper: float | None
    velocity: float | None
    line: int

    @property
    def movable(self) -> bool:
        """True for a revolute, continuous or prismatic joint."""
        return self.type in MOVABLE


@dataclass
class Mesh:
    """A mesh a link's visual or collision names, and the line that names it."""

    filename: str
    line: int


@dataclass
class Urdf:
    """A parsed URDF: its file, the robot's name, links (name -> line), joints by name, meshes."""

    path: Path
    name: str
    links: dict[str, int]
    joints: dict[str, Joint]
    meshes: list[Mesh]
    text: str

    def error(self, message: str, line: int | None = None) -> ConfigError:
        """A :class:`ConfigError` at ``line`` of this URDF."""
        return ConfigError(message, str(self.path), line)

    @property
    def root(self) -> str:
        """The one link that is no joint's child."""
        children = {j.child for j in self.joints.values()}
        roots = [name for name in self.links if name not in children]
        if len(roots) != 1:
            raise self.error(f"a robot has one root link, this one has {len(roots)}: {', '.join(roots) or 'none'}")
        return roots[0]

    def check_link(self, name: str, what: str) -> None:
        """A :class:`ConfigError` unless ``name`` is a link of this URDF (``what`` names the field)."""
        if name not in self.links:
            known = ", ".join(self.links)
            raise self.error(f"{what}: no link {name!r} in the URDF{did_you_mean(name, self.links)} (links: {known})")

    def chain(self, tip: str) -> list[Joint]:
        """The joints from the root to link ``tip``, root first."""
        self.check_link(tip, "end_effector")
        by_child = {j.child: j for j in self.joints.values()}
        out, link, seen = [], tip, set()
        while link in by_child:
            if link in seen:
                raise self.error(f"the joints form a loop through link {link!r}")
            seen.add(link)
            j = by_child[link]
            out.append(j)
            link = j.parent
        return out[::-1]

    def children_of(self, link: str) -> list[Joint]:
        """The joints whose parent is ``link``."""
        return [j for j in self.joints.values() if j.parent == link]


def _parse_xml(data: bytes, file: str) -> Element:
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Element] = []
    root: list[Element] = []

    def start(tag, attrib):
        if len(stack) > 64:
            raise ConfigError("elements nest more than 64 deep", file, parser.CurrentLineNumber)
        e = Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else root).append(e)
        stack.append(e)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    # an entity expansion bomb is an error, not gigabytes: refuse a DTD's entities outright
    parser.EntityDeclHandler = lambda *a: (_ for _ in ()).throw(
        ConfigError("entity declarations are not allowed in a URDF", file, parser.CurrentLineNumber)
    )
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as e:
        raise ConfigError(f"not valid XML: {xml.parsers.expat.errors.messages[e.code]}", file, e.lineno) from None
    if not root:
        raise ConfigError("not valid XML: no element", file, 1)
    return root[0]


def _numbers(e: Element | None, key: str, n: int, default: tuple, file: str) -> np.ndarray:
    if e is None or key not in e.attrib:
        return np.array(default, float)
    try:
        v = np.array([float(s) for s in e.attrib[key].split()], float)
    except ValueError:
        v = np.array([])
    if v.shape != (n,) or not np.isfinite(v).all():
        raise ConfigError(f"<{e.tag} {key}> must be {n} finite numbers, got {e.attrib[key]!r}", file, e.line)
    return v


def _limit(e: Element | None, key: str, file: str) -> float | None:
    if e is None or key not in e.attrib:
        return None
    try:
        v = float(e.attrib[key])
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise ConfigError(f"<limit {key}> must be a finite number, got {e.attrib[key]!r}", file, e.line)
    return v


def read_urdf(path: str | Path) -> Urdf:
    """The URDF at ``path``; anything a robot cannot be built from is a :class:`ConfigError`
    at its line (not XML, no ``<robot>``, a joint without a parent, limits that are not numbers)."""
    path = Path(path)
    file = str(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_URDF_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"cannot read the URDF: {e.strerror}", file) from None
    if len(data) > MAX_URDF_BYTES:
        raise ConfigError(f"a URDF of more than {MAX_URDF_BYTES // 2**20} MiB is not read", file)
    top = _parse_xml(data, file)
    if top.tag != "robot":
        raise ConfigError(f"a URDF's top element is <robot>, this one's is <{top.tag}>", file, top.line)
    links: dict[str, int] = {}
    joints: dict[str, Joint] = {}
    meshes: list[Mesh] = []
    for e in top.children:
        if e.tag == "link":
            name = e.attrib.get("name")
            if not name:
                raise ConfigError("a <link> without a name", file, e.line)
            if name in links:
                raise ConfigError(f"link {name!r} is defined twice (first at line {links[name]})", file, e.line)
            links[name] = e.line
            for m in e.iter("mesh"):
                if not m.attrib.get("filename"):
                    raise ConfigError("a <mesh> without a filename", file, m.line)
                meshes.append(Mesh(m.attrib["filename"], m.line))
    for e in top.children:
        if e.tag != "joint":
            continue
        name, kind = e.attrib.get("name"), e.attrib.get("type")
        if not name:
            raise ConfigError("a <joint> without a name", file, e.line)
        if name in joints:
            raise ConfigError(f"joint {name!r} is defined twice", file, e.line)
        if kind not in JOINT_TYPES:
            raise ConfigError(f"joint {name!r}: unknown type {kind!r}{did_you_mean(kind, JOINT_TYPES)}", file, e.line)
        ends = {}
        for which in ("parent", "child"):
            el = e.find(which)
            link = el.attrib.get("link") if el is not None else None
            if not link:
                raise ConfigError(f"joint {name!r} has no <{which} link=...>", file, e.line)
            if link not in links:
                raise ConfigError(
                    f"joint {name!r}: its {which} {link!r} is not a link{did_you_mean(link, links)}", file, el.line
                )
            ends[which] = link
        origin, lim = e.find("origin"), e.find("limit")
        axis = _numbers(e.find("axis"), "xyz", 3, (1.0, 0.0, 0.0), file)
        if kind in MOVABLE:
            norm = float(np.linalg.norm(axis))
            if norm < 1e-9:
                raise ConfigError(f"joint {name!r}: its axis is zero", file, e.line)
            axis = axis / norm
        lower, upper = _limit(lim, "lower", file), _limit(lim, "upper", file)
        if kind in ("revolute", "prismatic") and (lower is None or upper is None):
            raise ConfigError(f"joint {name!r}: a {kind} joint needs <limit lower=... upper=...>", file, e.line)
        if lower is not None and upper is not None and lower > upper:
            raise ConfigError(f"joint {name!r}: its lower limit {lower:g} is above its upper {upper:g}", file, lim.line)
        joints[name] = Joint(
            name,
            kind,
            ends["parent"],
            ends["child"],
            _numbers(origin, "xyz", 3, (0, 0, 0), file),
            _numbers(origin, "rpy", 3, (0, 0, 0), file),
            axis,
            lower,
            upper,
            _limit(lim, "velocity", file),
            e.line,
        )
    if not links:
        raise ConfigError("the URDF has no <link>", file, top.line)
    seen: dict[str, str] = {}
    for j in joints.values():
        if j.child in seen:
            raise ConfigError(
                f"link {j.child!r} is the child of two joints ({seen[j.child]!r}, {j.name!r})", file, j.line
            )
        seen[j.child] = j.name
    return Urdf(path, top.attrib.get("name", path.stem), links, joints, meshes, data.decode("utf-8", "replace"))


def resolve_mesh(filename: str, urdf_path: Path, packages: dict[str, Path] | None = None) -> Path | None:
    """The file a ``<mesh filename>`` names (``package://``, ``file://`` or a path relative to
    the URDF), or None where none of the places searched holds it."""
    if filename.startswith("file://"):
        p = Path(filename[len("file://") :])
        return p if p.is_file() else None
    if not filename.startswith("package://"):
        p = Path(filename) if Path(filename).is_absolute() else urdf_path.parent / filename
        return p if p.is_file() else None
    name, _, rest = filename[len("package://") :].partition("/")
    candidates = []
    for folder in [urdf_path.parent, *urdf_path.parent.parents]:
        candidates += [folder, folder / name] if folder.name == name else [folder / name]
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            candidates += [Path(entry) / name, *Path(entry).glob(f"*/{name}")]
    if packages and name in packages:
        candidates.append(Path(packages[name]))
    for folder in candidates:
        if folder.name == name and (folder / rest).is_file():
            return folder / rest
    return None


def missing_meshes(urdf: Urdf, packages: dict[str, Path] | None = None) -> list[Mesh]:
    """The meshes of ``urdf`` that no search place holds."""
    return [m for m in urdf.meshes if resolve_mesh(m.filename, urdf.path, packages) is None]


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def joint_transform(j: Joint, q: float = 0.0) -> np.ndarray:
    """The 4x4 transform from ``j``'s parent link to its child at joint position ``q``."""
    T = np.eye(4)
    T[:3, :3] = _rpy_matrix(j.rpy)
    T[:3, 3] = j.xyz
    if j.type in ("revolute", "continuous"):
        x, y, z = j.axis
        K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
        R = np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K
        M = np.eye(4)
        M[:3, :3] = R
        T = T @ M
    elif j.type == "prismatic":
        M = np.eye(4)
        M[:3, 3] = j.axis * q
        T = T @ M
    return T
