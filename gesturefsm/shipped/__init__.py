"""The files gesturefsm ships: gestures/, behaviours/, scenes/, examples/ (scenarios, label maps)
and robots/, found through :mod:`importlib.resources`, so an installed wheel reads them from any
directory.

They live here, inside the package, in the same layout as in a clone (where the repository root
links ``gestures``, ``examples``... to these folders), so the relative references between them
(``scene: ../scenes/pick_place.yaml``) hold in both.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from gesturefsm.errors import ConfigError, GesturefsmError

FOLDERS = ("gestures", "behaviours", "scenes", "examples", "robots")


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
    return inside if inside.is_file() else p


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
    close = difflib.get_close_matches(name_or_path, names, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ConfigError(
        f"no such scenario file or shipped example{hint} (shipped: {', '.join(names)}; "
        "gesturefsm examples describes them)",
        name_or_path,
    )
