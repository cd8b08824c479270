"""``gesturefsm check``: which kind of YAML a file is, and whether it is valid."""

from __future__ import annotations

from pathlib import Path

from gesturefsm.errors import ConfigError
from gesturefsm.yamlio import load_yaml


def check_file(path: str | Path) -> str:
    """Validate one file and return its kind; raise :class:`ConfigError` at the first problem."""
    from gesturefsm.recognize.gestureset import parse_gestures

    data = load_yaml(path)
    if isinstance(data, dict) and ({"static", "dynamic", "values", "latches"} & set(data)):
        parse_gestures(data, str(path))
        return "gestures"
    raise ConfigError("not a file gesturefsm knows: a gesture file has static:, dynamic: or values:",
                      str(path), 1)
