"""YAML that remembers where things were, so errors can say ``file:line``.

Every mapping loaded here carries its line under the key ``__line__``; helpers
read typed fields and raise :class:`ConfigError` naming file, line and field.

Files are untrusted: :func:`load_yaml` reads at most ``MAX_YAML_BYTES`` (so
``scene: /dev/zero`` is an error, not a hang), and the composed node graph is
checked before anything is built from it: at most ``MAX_ALIASES`` aliases, at most
``MAX_NODES`` nodes once aliases are expanded (a "billion laughs" tree reached
5.4 GB), at most ``MAX_DEPTH`` levels. Error messages show values through
:func:`short`, never a whole tree. Numbers follow YAML 1.2: ``1e-3`` and ``9e1``
are floats (YAML 1.1 reads them as strings).
"""

from __future__ import annotations

import re
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from collections.abc import Iterable

import yaml

from gesturefsm import inputfile
from gesturefsm.errors import ConfigError
from gesturefsm.registry import did_you_mean

MAX_YAML_BYTES = 4 * 2**20  # our largest file is a few kB
MAX_ALIASES = 1000
MAX_NODES = 200_000  # nodes after alias expansion
MAX_DEPTH = 64

LINE = "__line__"
KEY_LINES = "__keylines__"  # key -> its line, for values that are not mappings (a list of names)


class _LineLoader(yaml.SafeLoader):
    """A SafeLoader that stores each mapping's line in ``__line__``."""


def _construct_mapping(loader, node, deep=False):
    # a key given here may override one a merge (``<<: *defaults``) brought: only two given here clash
    explicit = [k for k, _ in node.value if k.tag != "tag:yaml.org,2002:merge"]
    loader.flatten_mapping(node)
    lines, given = {}, set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if any(key_node is k for k in explicit):
            if key in given:
                raise ConfigError(f"duplicate key {key!r}", loader.name, key_node.start_mark.line + 1)
            given.add(key)
        lines[key] = key_node.start_mark.line + 1
    mapping = yaml.SafeLoader.construct_mapping(loader, node, deep=deep)
    mapping[LINE] = node.start_mark.line + 1
    mapping[KEY_LINES] = lines
    return mapping


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


class Seq(list):
    """A YAML list that remembers each item's line (``lines``): a plain name in a list
    (``criteria: [no_colision]``) has no mapping to carry its line."""

    lines: list[int]


def _construct_sequence(loader, node):
    seq = Seq()
    seq.lines = [n.start_mark.line + 1 for n in node.value]
    yield seq  # first, as PyYAML's own list constructor does, so an alias inside it resolves
    seq.extend(loader.construct_sequence(node))


def item_line(items: list, index: int, default: int | None = None) -> int | None:
    """The line of ``items[index]`` when ``items`` came from YAML, else ``default``."""
    lines = getattr(items, "lines", None)
    return lines[index] if lines is not None and index < len(lines) else default


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)
# a loaded list written back (the dashboard's saved gesture file) is written as the list it is
yaml.SafeDumper.add_representer(Seq, yaml.representer.SafeRepresenter.represent_list)

# YAML 1.2 booleans: only true/false. PyYAML's 1.1 default would read the keys
# `on:` / `off:` of every hysteresis threshold (and `yes`, `no`) as booleans.
_LineLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_LineLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
# YAML 1.2 floats without a dot (1e-3, 9e1); 1.1's resolver needs the dot. Checked after 1.1's int.
_LineLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789")
)


def kind_name(v: Any) -> str:
    """The name of a value's type for a message: ``list`` for a YAML list too (a :class:`Seq`)."""
    return "list" if isinstance(v, list) else type(v).__name__


def short(v: Any, limit: int = 60) -> str:
    """``repr(v)`` for an error message, cut to ``limit`` characters (a value may be a big tree)."""
    if isinstance(v, (dict, list)) and len(v) > 20:  # never build the repr of a huge tree
        return f"a {kind_name(v)} of {len(v)} items"
    text = repr(strip_lines(v) if isinstance(v, (dict, list)) else v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _check_graph(root, name: str) -> None:
    """Refuse a node graph too deep, or too big once its aliases are expanded (iteratively:
    a deep file must not overflow our stack either)."""
    size: dict[int, int] = {}
    on_path: set[int] = set()

    def children(node):
        if isinstance(node, yaml.MappingNode):
            return [n for pair in node.value for n in pair]
        if isinstance(node, yaml.SequenceNode):
            return node.value
        return []

    stack = [(root, 1, False)]
    while stack:
        node, depth, done = stack.pop()
        key = id(node)
        if done:
            on_path.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in children(node))
            if size[key] > MAX_NODES:
                raise ConfigError(
                    f"aliases expand to more than {MAX_NODES} nodes (limit)", name, node.start_mark.line + 1
                )
            continue
        if key in size:
            continue
        if key in on_path:
            raise ConfigError(
                "an alias refers to its own anchor (a recursive structure)", name, node.start_mark.line + 1
            )
        if depth > MAX_DEPTH:
            raise ConfigError(f"nested deeper than {MAX_DEPTH} levels (limit)", name, node.start_mark.line + 1)
        on_path.add(key)
        stack.append((node, depth, True))
        stack.extend((c, depth + 1, False) for c in children(node) if id(c) not in size)


def load_yaml(path: str | Path) -> Any:
    """Parse a YAML file within the limits above; every failure is a :class:`ConfigError` naming
    the file (and the line where there is one)."""
    path = Path(path)
    data = inputfile.read_bytes(path, MAX_YAML_BYTES, ConfigError, "YAML file")  # /dev/zero, a FIFO: one line
    text = inputfile.decode_text(data, str(path), ConfigError)
    return loads(text, str(path))


class _Aliases(_LineLoader):
    """Counts aliases as they are composed (the expansion is checked on the whole graph)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self.alias_count = getattr(self, "alias_count", 0) + 1
            if self.alias_count > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise ConfigError(f"more than {MAX_ALIASES} aliases (limit)", self.name, mark.line + 1)
        return super().compose_node(parent, index)


def loads(text: str, name: str = "<string>") -> Any:
    """Parse YAML text within the limits above."""
    if len(text) > MAX_YAML_BYTES:
        raise ConfigError(f"over the YAML size limit of {MAX_YAML_BYTES} bytes", name)
    loader = None
    try:
        loader = _Aliases(text)  # the reader checks the characters here (a NUL byte), so inside the try
        loader.name = name
        node = loader.get_single_node()
        if node is None:
            return None
        _check_graph(node, name)
        return loader.construct_document(node)
    except ConfigError:
        raise
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        if isinstance(e, yaml.reader.ReaderError):
            ch = chr(e.character) if isinstance(e.character, int) else e.character
            raise ConfigError(
                f"not valid YAML: character {ch!r} at position {e.position} is not allowed",
                name,
                text[: e.position].count("\n") + 1,
            ) from None
        raise ConfigError(
            f"not valid YAML: {getattr(e, 'problem', None) or e}", name, mark.line + 1 if mark else None
        ) from None
    except RecursionError:
        raise ConfigError(f"nested deeper than {MAX_DEPTH} levels (limit)", name) from None
    except (TypeError, ValueError, OverflowError) as e:  # e.g. an unhashable key: `{[1]: 2}`
        raise ConfigError(f"not valid YAML: {short(str(e))}", name) from None
    finally:
        if loader is not None:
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
            raise ConfigError(f"{what} must be a mapping, got {kind_name(data)}", file, line)
        self.data, self.file, self.what = data, file, what
        self.line = data.get(LINE, line)

    def error(self, message: str, key: str | None = None) -> ConfigError:
        """An error at this mapping's line, or at the line of its field ``key``."""
        return ConfigError(message, self.file, self.line_of(key) if key is not None else self.line)

    def keys(self) -> list[str]:
        """The mapping's keys, without the line markers."""
        return [k for k in self.data if k not in (LINE, KEY_LINES)]

    def line_of(self, key: str) -> int | None:
        """The line of ``key`` (for errors about a plain value under it)."""
        return self.data.get(KEY_LINES, {}).get(key, self.line)

    def check_keys(self, allowed: Iterable[str]) -> None:
        """Fail at the field's line on a key not in ``allowed``, naming the closest allowed one."""
        allowed = list(allowed)
        for k in self.keys():
            if k not in allowed:
                hint = did_you_mean(str(k), allowed)
                raise self.error(f"{self.what}: unknown field {k!r}{hint} (allowed: {', '.join(allowed)})", k)

    def check_version(self, supported: int) -> None:
        """Files say ``version: N``; a reader accepts exactly the version it knows."""
        v = self.get("version", supported)
        if v != supported:
            raise self.error(f"version {short(v)} is not supported (this is version {supported})", "version")

    def has(self, key: str) -> bool:
        """True when the mapping has ``key``."""
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        """The value of ``key``, or ``default``, unchecked."""
        return self.data.get(key, default)

    def require(self, key: str) -> Any:
        """The value of ``key``; missing: a :class:`ConfigError`."""
        if key not in self.data:
            raise self.error(f"{self.what}: missing field {key!r}")
        return self.data[key]

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        min: float | None = None,
        max: float | None = None,
        required: bool = False,
    ) -> float | None:
        """The finite number at ``key`` within ``min`` and ``max`` (``default`` when absent, unless
        ``required``); anything else is a :class:`ConfigError` at its line."""
        if key not in self.data:
            if required:
                raise self.error(f"{self.what}: missing field {key!r}")
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(f"{self.what}.{key} must be a number, got {short(v)}", key)
        v = float(v)
        if v != v or v in (float("inf"), float("-inf")):
            raise self.error(f"{self.what}.{key} must be finite, got {v!r}", key)
        if min is not None and v < min:
            raise self.error(f"{self.what}.{key} must be >= {min}, got {v!r}", key)
        if max is not None and v > max:
            raise self.error(f"{self.what}.{key} must be <= {max}, got {v!r}", key)
        return v

    def string(
        self, key: str, default: str | None = None, *, required: bool = False, choices: Iterable[str] | None = None
    ) -> str | None:
        """The string at ``key``, one of ``choices`` when given (``default`` when absent, unless
        ``required``); anything else is a :class:`ConfigError` at its line."""
        if key not in self.data:
            if required:
                raise self.error(f"{self.what}: missing field {key!r}")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise self.error(f"{self.what}.{key} must be a string, got {short(v)}", key)
        if choices is not None and v not in (choices := list(choices)):
            raise self.error(f"{self.what}.{key} must be one of {', '.join(choices)}, got {short(v)}", key)
        return v

    def strings(self, key: str) -> list[str]:
        """A string or a list of strings (empty when absent)."""
        v = self.data.get(key, [])
        if isinstance(v, str):
            return [v]
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise self.error(f"{self.what}.{key} must be a name or a list of names, got {short(v)}", key)
        return v

    def boolean(self, key: str, default: bool = False) -> bool:
        """The true or false at ``key`` (``default`` when absent); anything else is a :class:`ConfigError`."""
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise self.error(f"{self.what}.{key} must be true or false, got {short(v)}", key)
        return v

    def sub(self, key: str, what: str | None = None) -> "Doc":
        """The mapping at ``key`` (required) as a :class:`Doc` described as ``what``."""
        return Doc(self.require(key), self.file, what or f"{self.what}.{key}", self.line_of(key))

    def list(self, key: str, *, required: bool = False) -> list:
        """The list at ``key`` (empty when absent, unless ``required``); else a :class:`ConfigError`."""
        if key not in self.data:
            if required:
                raise self.error(f"{self.what}: missing field {key!r}")
            return []
        v = self.data[key]
        if not isinstance(v, list):
            raise self.error(f"{self.what}.{key} must be a list, got {kind_name(v)}", key)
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


class Problems(ConfigError):
    """Several problems, each a :class:`ConfigError` at its own file and line: what a checker
    found going on past a bad part (``gesturefsm check`` prints them all, one a line)."""

    def __init__(self, errors: list[ConfigError]):
        self.errors = errors
        first = errors[0]
        super().__init__(first.message, first.file, first.line)

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)


class Collector:
    """Problems gathered part by part: a part that fails is noted and the next one is read, so
    one run names every mistake of a file, not only its first."""

    def __init__(self):
        self.errors: list[ConfigError] = []

    @contextmanager
    def part(self):
        """Read one part (a state, a transition, a step); a :class:`ConfigError` in it is kept."""
        try:
            yield
        except Problems as e:
            self.errors.extend(e.errors)
        except ConfigError as e:
            self.errors.append(e)

    def check(self) -> None:
        """Raise what was gathered: the one problem as it was, several as :class:`Problems`
        in the order they were found (what a later part depends on is read first)."""
        if len(self.errors) == 1:
            raise self.errors[0]
        if self.errors:
            raise Problems(self.errors)
