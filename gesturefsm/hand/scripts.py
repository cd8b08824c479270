"""Loading synthetic-hand scripts from YAML, with ``file:line`` errors."""

from __future__ import annotations

from pathlib import Path

from gesturefsm.errors import ConfigError
from gesturefsm.hand.synthetic import Variability
from gesturefsm.yamlio import KEY_LINES, LINE, load_yaml, strip_lines


def load_script(path: str | Path) -> tuple[list[dict], dict]:
    """A script file: a list of steps, or ``{steps: [...], variability: {...}}``.

    Returns the steps (each with ``__line__``) and the variability overrides.
    """
    doc = load_yaml(path)
    var: dict = {}
    if isinstance(doc, dict):
        var = doc.get("variability") or {}
        if not isinstance(var, dict):
            raise ConfigError("variability must be a mapping", str(path), doc.get(LINE))
        fields = Variability.__dataclass_fields__
        for k in var:
            if k not in (LINE, KEY_LINES) and k not in fields:
                raise ConfigError(f"unknown variability field {k!r} (known: {', '.join(fields)})",
                                  str(path), var.get(LINE))
        var = strip_lines(var)
        doc = doc.get("steps")
    if not isinstance(doc, list) or not doc:
        raise ConfigError("a script is a non-empty list of steps (or a mapping with steps:)", str(path), 1)
    return doc, var
