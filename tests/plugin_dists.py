"""A plugin installed the way pip leaves one, without pip: its modules and a ``NAME.dist-info``
folder (METADATA, entry_points.txt) in a folder put on ``sys.path``, where
``importlib.metadata`` finds its entry points as it finds any installed distribution's."""

from __future__ import annotations

from pathlib import Path


def write_plugin(folder: Path, name: str, entry_points: dict[str, dict[str, str]], modules: dict[str, str]) -> Path:
    """Distribution ``name`` in ``folder``: ``modules`` (file name -> source) and its entry points
    (group -> {entry name: "module:attr"}). Returns ``folder``, to put on ``sys.path``."""
    folder.mkdir(parents=True, exist_ok=True)
    for file, source in modules.items():
        (folder / file).write_text(source)
    info = folder / f"{name.replace('-', '_')}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "".join(f"[{g}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()) + "\n" for g, eps in entry_points.items())
    )
    return folder
