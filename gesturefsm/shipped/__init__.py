"""The files gesturefsm ships: gestures/, behaviours/, scenes/, examples/ (scenarios, label maps),
robots/ and arms/, found through :mod:`importlib.resources`, so an installed wheel reads them from any
directory.

They live here, inside the package, in the same layout as in a clone (where the repository root
links ``gestures``, ``examples``... to these folders), so the relative references between them
(``scene: ../scenes/pick_place.yaml``) hold in both.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from gesturefsm.errors import ConfigError, GesturefsmError
from gesturefsm.registry import did_you_mean

FOLDERS = ("gestures", "behaviours", "scenes", "examples", "robots", "arms")
# models/ is not linked from a clone's root: there it is where one's own models are trained
LAYOUT = (*FOLDERS, "models")

# what a YAML field names -> the shipped folder its bare names live in
# (``scene: pick_place`` is scenes/pick_place.yaml)
KINDS = {
    "scene": "scenes",
    "behaviour": "behaviours",
    "gestures": "gestures",
    "scenario": "examples",
    "model": "models",
    "arm": "arms",
}


@dataclass
class Example:
    """A shipped scenario: ``gesturefsm run NAME`` runs it."""

    name: str
    path: Path
    description: str


def folder() -> Path:
    """The folder holding the shipped files."""
    root = resources.files(__name__)
    if not isinstance(root, Path):  # a zipped install: our YAML loaders read real files
        raise GesturefsmError(
            f"gesturefsm's shipped files are inside an archive ({root}); install it unpacked (pip install does)"
        )
    return root


def path(relative: str) -> Path:
    """A shipped file by its path in the layout, e.g. ``path("gestures/thesis.yaml")``."""
    return folder() / relative


def resolve(given: str | Path) -> Path:
    """``given`` if it exists; else, for a relative path in the shipped layout
    (``examples/labels/mmhgr.yaml``, ``gestures/thesis.yaml``), the shipped file, so the paths
    the README and ``--help`` give work from any directory; else ``given`` (its loader says
    it is missing)."""
    p = Path(given)
    if p.exists() or p.is_absolute() or not p.parts or p.parts[0] not in FOLDERS:
        return p
    inside = folder() / p
    return inside if inside.exists() else p


def names(kind: str) -> list[str]:
    """The shipped names of one kind of file (``names("scene")``: all_tasks, button, ...)."""
    where = folder() / KINDS[kind]
    if kind == "model":
        return sorted(p.name for p in where.iterdir() if p.is_dir()) if where.is_dir() else []
    return sorted(p.stem for p in where.glob("*.yaml"))


def named(value: str, kind: str) -> Path | None:
    """The shipped file ``value`` names, or None: a bare name of that kind (``pick_place``), or a
    path in the shipped layout, leading ``../`` dropped (``../scenes/drawer.yaml``, as a copied
    shipped file says)."""
    given = Path(value)
    if given.is_absolute() or not given.parts:
        return None
    if len(given.parts) == 1 and not given.suffix:
        inside = folder() / KINDS[kind] / (value if kind == "model" else f"{value}.yaml")
    else:
        parts = list(given.parts)
        while parts and parts[0] == "..":
            parts.pop(0)
        if not parts or parts[0] not in LAYOUT:
            return None
        inside = folder().joinpath(*parts)
    return inside if inside.exists() else None


def reference(value: str, base: Path, kind: str) -> Path:
    """The file a YAML file's field names: the path itself, relative to ``base`` (the YAML's
    folder, ``../`` read as a shell does) when it exists, since one's own file comes first; else
    the shipped file of that name (:func:`named`); else the path (its caller says it is missing)."""
    given = Path(value)
    own = given if given.is_absolute() else Path(os.path.normpath(base / given))
    if own.exists():
        return own
    return named(value, kind) or own


def missing(value: str, path: Path, kind: str) -> str:
    """What to say about a reference that resolves to nothing: the path tried and the shipped names."""
    known = names(kind)
    hint = did_you_mean(Path(value).stem, known)
    return f"no such file {str(path)!r}{hint} (nor a shipped {kind}: {', '.join(known) or 'none'})"


def checkable(value: str) -> Path:
    """What ``gesturefsm check VALUE`` checks: ``value`` when it exists; else the shipped file
    or folder it names, a shipped example first (``pick_place``, as ``run`` reads it), then a
    scene, behaviour or gesture file, then a path in the shipped layout (``examples/``); else
    ``value`` (check says it is missing)."""
    given = Path(value)
    if given.exists():
        return given
    for kind in ("scenario", "scene", "behaviour", "gestures"):
        found = named(value, kind)
        if found is not None and found.is_file():
            return found
    return resolve(value)


def examples() -> list[Example]:
    """Every shipped scenario (examples/*.yaml), by name, with its own description."""
    from gesturefsm.yamlio import load_yaml

    out = []
    for p in sorted((folder() / "examples").glob("*.yaml")):
        doc = load_yaml(p)
        desc = doc.get("description", "") if isinstance(doc, dict) else ""
        out.append(Example(p.stem, p, str(desc)))
    return out


def scenario(name_or_path: str) -> Path:
    """A scenario file: ``name_or_path`` if it is a file, else the shipped example of that name
    (``pick_place``). An unknown name says which names there are and which is closest."""
    given = Path(name_or_path)
    if given.exists() or given.suffix or len(given.parts) > 1:
        return given  # a path: its loader says if it is missing or wrong
    names = [e.name for e in examples()]
    if name_or_path in names:
        return folder() / "examples" / f"{name_or_path}.yaml"
    raise ConfigError(
        f"no such scenario file or shipped example{did_you_mean(name_or_path, names)} (shipped: "
        f"{', '.join(names)}; gesturefsm examples describes them)",
        name_or_path,
    )
