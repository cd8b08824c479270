"""Loading synthetic-hand scripts from YAML, with ``file:line`` errors."""

from __future__ import annotations

from pathlib import Path

import yaml

from gesturefsm.errors import ConfigError
from gesturefsm.hand.synthetic import Variability


class _LineLoader(yaml.SafeLoader):
    """A SafeLoader that remembers the line of every mapping (``__line__``)."""


def _construct_mapping(loader, node, deep=False):
    mapping = yaml.SafeLoader.construct_mapping(loader, node, deep=deep)
    mapping["__line__"] = node.start_mark.line + 1
    return mapping


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_yaml_with_lines(path: str | Path):
    """YAML with ``__line__`` in every mapping; :class:`ConfigError` with the line on a syntax error."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"cannot read: {e.strerror}", str(path)) from None
    try:
        return yaml.load(text, Loader=_LineLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise ConfigError(f"not valid YAML: {getattr(e, 'problem', None) or e}", str(path),
                          mark.line + 1 if mark else None) from None


def strip_lines(obj):
    if isinstance(obj, dict):
        return {k: strip_lines(v) for k, v in obj.items() if k != "__line__"}
    if isinstance(obj, list):
        return [strip_lines(v) for v in obj]
    return obj


def load_script(path: str | Path) -> tuple[list[dict], dict]:
    """A script file: a list of steps, or ``{steps: [...], variability: {...}}``.

    Returns the steps (each with ``__line__``) and the variability overrides.
    """
    doc = load_yaml_with_lines(path)
    var: dict = {}
    if isinstance(doc, dict):
        var = doc.get("variability") or {}
        if not isinstance(var, dict):
            raise ConfigError("variability must be a mapping", str(path), doc.get("__line__"))
        fields = Variability.__dataclass_fields__
        for k in var:
            if k != "__line__" and k not in fields:
                raise ConfigError(f"unknown variability field {k!r} (known: {', '.join(fields)})",
                                  str(path), var.get("__line__"))
        var = strip_lines(var)
        doc = doc.get("steps")
    if not isinstance(doc, list) or not doc:
        raise ConfigError("a script is a non-empty list of steps (or a mapping with steps:)", str(path), 1)
    return doc, var
