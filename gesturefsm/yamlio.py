"""YAML that remembers where things were, so errors can say ``file:line``.

Every mapping loaded here carries its line under the key ``__line__``; helpers
read typed fields and raise :class:`ConfigError` naming file, line and field.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any, Iterable

import yaml

from gesturefsm.errors import ConfigError

LINE = "__line__"
KEY_LINES = "__keylines__"  # key -> its line, for values that are not mappings (a list of names)


class _LineLoader(yaml.SafeLoader):
    """A SafeLoader that stores each mapping's line in ``__line__``."""


def _construct_mapping(loader, node, deep=False):
    loader.flatten_mapping(node)
    lines = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in lines:
            raise ConfigError(f"duplicate key {key!r}", loader.name, key_node.start_mark.line + 1)
        lines[key] = key_node.start_mark.line + 1
    mapping = yaml.SafeLoader.construct_mapping(loader, node, deep=deep)
    mapping[LINE] = node.start_mark.line + 1
    mapping[KEY_LINES] = lines
    return mapping


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)

# YAML 1.2 booleans: only true/false. PyYAML's 1.1 default would read the keys
# `on:` / `off:` of every hysteresis threshold (and `yes`, `no`) as booleans.
_LineLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_LineLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))


def load_yaml(path: str | Path) -> Any:
    """Parse a YAML file; syntax errors become :class:`ConfigError` with the line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"cannot read: {e.strerror}", str(path)) from None
    return loads(text, str(path))


def loads(text: str, name: str = "<string>") -> Any:
    loader = _LineLoader(text)
    loader.name = name
    try:
        return loader.get_single_data()
    except ConfigError:
        raise
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise ConfigError(f"not valid YAML: {getattr(e, 'problem', None) or e}", name,
                          mark.line + 1 if mark else None) from None
    finally:
        loader.dispose()


def strip_lines(obj: Any) -> Any:
    """The same data without ``__line__`` keys."""
    if isinstance(obj, dict):
        return {k: strip_lines(v) for k, v in obj.items() if k not in (LINE, KEY_LINES)}
    if isinstance(obj, list):
        return [strip_lines(v) for v in obj]
    return obj


class Doc:
    """Typed access to one YAML mapping, with errors at its line."""

    def __init__(self, data: Any, file: str, what: str, line: int | None = None):
        if not isinstance(data, dict):
            raise ConfigError(f"{what} must be a mapping, got {type(data).__name__}", file, line)
        self.data, self.file, self.what = data, file, what
        self.line = data.get(LINE, line)

    def error(self, message: str, key: str | None = None) -> ConfigError:
        """An error at this mapping's line, or at the line of its field ``key``."""
        return ConfigError(message, self.file, self.line_of(key) if key is not None else self.line)

    def keys(self) -> list[str]:
        return [k for k in self.data if k not in (LINE, KEY_LINES)]

    def line_of(self, key: str) -> int | None:
        """The line of ``key`` (for errors about a plain value under it)."""
        return self.data.get(KEY_LINES, {}).get(key, self.line)

    def check_keys(self, allowed: Iterable[str]) -> None:
        allowed = list(allowed)
        for k in self.keys():
            if k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise self.error(f"{self.what}: unknown field {k!r}{hint} (allowed: {', '.join(allowed)})")

    def check_version(self, supported: int) -> None:
        """Files say ``version: N``; a reader accepts exactly the version it knows."""
        v = self.get("version", supported)
        if v != supported:
            raise self.error(f"version {v!r} is not supported (this is version {supported})", "version")

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def require(self, key: str) -> Any:
        if key not in self.data:
            raise self.error(f"{self.what}: missing field {key!r}")
        return self.data[key]

    def number(self, key: str, default: float | None = None, *, min: float | None = None,
               max: float | None = None, required: bool = False) -> float | None:
        if key not in self.data:
            if required:
                raise self.error(f"{self.what}: missing field {key!r}")
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(f"{self.what}.{key} must be a number, got {v!r}", key)
        v = float(v)
        if v != v or v in (float("inf"), float("-inf")):
            raise self.error(f"{self.what}.{key} must be finite, got {v!r}", key)
        if min is not None and v < min:
            raise self.error(f"{self.what}.{key} must be >= {min}, got {v!r}", key)
        if max is not None and v > max:
            raise self.error(f"{self.what}.{key} must be <= {max}, got {v!r}", key)
        return v

    def string(self, key: str, default: str | None = None, *, required: bool = False,
               choices: Iterable[str] | None = None) -> str | None:
        if key not in self.data:
            if required:
                raise self.error(f"{self.what}: missing field {key!r}")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise self.error(f"{self.what}.{key} must be a string, got {v!r}", key)
        if choices is not None and v not in (choices := list(choices)):
            raise self.error(f"{self.what}.{key} must be one of {', '.join(choices)}, got {v!r}", key)
        return v

    def strings(self, key: str) -> list[str]:
        """A string or a list of strings (empty when absent)."""
        v = self.data.get(key, [])
        if isinstance(v, str):
            return [v]
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise self.error(f"{self.what}.{key} must be a name or a list of names, got {v!r}", key)
        return v

    def boolean(self, key: str, default: bool = False) -> bool:
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise self.error(f"{self.what}.{key} must be true or false, got {v!r}", key)
        return v

    def sub(self, key: str, what: str | None = None) -> "Doc":
        return Doc(self.require(key), self.file, what or f"{self.what}.{key}", self.line)

    def list(self, key: str, *, required: bool = False) -> list:
        if key not in self.data:
            if required:
                raise self.error(f"{self.what}: missing field {key!r}")
            return []
        v = self.data[key]
        if not isinstance(v, list):
            raise self.error(f"{self.what}.{key} must be a list, got {type(v).__name__}", key)
        return v


class UniqueNames:
    """Names declared in one file (gestures, objects): each once, none reserved."""

    def __init__(self, kind: str, reserved: tuple[str, ...] = ()):
        self.kind, self.reserved, self.seen = kind, reserved, set()

    def claim(self, doc: Doc) -> str:
        """Read ``doc``'s ``name``, name ``doc`` after it for later errors, and check it."""
        name = doc.string("name", required=True)
        doc.what = f"{self.kind} {name!r}"
        if name in self.reserved:
            raise doc.error(f"{doc.what}: the name is reserved (reserved: {', '.join(self.reserved)})", "name")
        if name in self.seen:
            raise doc.error(f"{doc.what}: declared twice", "name")
        self.seen.add(name)
        return name
