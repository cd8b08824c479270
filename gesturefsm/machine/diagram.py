"""Diagrams of a behaviour's machine, from transitions' own diagram support.

``.md``: mermaid text (no dependency); ``.svg`` / ``.png``: graphviz, when the
``graphviz`` Python package and its ``dot`` program are installed (otherwise a
clear error that says to use ``.md``).
"""

from __future__ import annotations

import re
from pathlib import Path

from gesturefsm.errors import ConfigError
from gesturefsm.machine.behaviour import load_behaviour


class _Model:
    """A stand-in model: diagrams need the machine's structure, not its actions."""


def draw(behaviour_path: str, out: str, scene: str | None = None) -> tuple[str, str]:
    """Write the diagram; returns its kind ("mermaid" or "graphviz") and the file written.
    An svg/png needs graphviz: without it, a :class:`ConfigError` and nothing written."""
    return _draw(behaviour_path, out, scene)


def _draw(behaviour_path: str, out: str, scene: str | None = None) -> tuple[str, str]:
    from gesturefsm.robot.scene import load_scene

    sc = load_scene(scene) if scene else None
    b = load_behaviour(behaviour_path, sc)
    suffix = Path(out).suffix.lower()
    if suffix == ".md":
        m = b.build(_Model(), graph=True, graph_engine="mermaid")
        text = _mermaid_ids(m.get_graph().draw(None))
        Path(out).write_text(f"# {b.path}\n\n{b.description}\n\n```mermaid\n{text}\n```\n")
        return "mermaid", out
    if suffix in (".svg", ".png"):
        import shutil

        try:
            import graphviz  # noqa: F401
        except ImportError:
            graphviz = None
        if graphviz is None or shutil.which("dot") is None:  # never a quiet .md in its place
            raise ConfigError(
                f"writing {suffix} needs graphviz (pip install graphviz, and its 'dot' program); "
                "-o NAME.md writes mermaid text without it",
                "--out",
            )
        m = b.build(_Model(), graph=True, graph_engine="graphviz")
        m.get_graph().draw(out, format=suffix[1:], prog="dot")
        return "graphviz", out
    raise ConfigError(f"unknown diagram format {suffix!r} (use .md, .svg or .png)", out)


def _mermaid_ids(text: str) -> str:
    """Mermaid ids may not contain '/': our state paths do."""

    def fix(match):
        return match.group(0).replace("/", "__")

    # ids appear after 'as ', in transitions 'a --> b', and in 'Class id', '[*] --> id'
    text = re.sub(r"(?<=as )[\w/]+", fix, text)
    text = re.sub(
        r"^(\s*)([\w/]+)(\s*-->\s*)([\w/*\[\]]+)",
        lambda m: m.group(1) + m.group(2).replace("/", "__") + m.group(3) + m.group(4).replace("/", "__"),
        text,
        flags=re.M,
    )
    text = re.sub(r"(?<=--> )[\w/]+", fix, text)
    text = re.sub(r"(?<=Class )[\w/]+", fix, text)
    text = re.sub(r"(?<=state )[\w/]+(?= \{)", fix, text)
    return text
