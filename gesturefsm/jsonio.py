"""Untrusted JSON, read within limits: size, nesting depth, number length; no NaN or Infinity.

Python's ``json`` reads whatever it is given: a 177 MB recording took 1.39 GB, a
deep nesting raises RecursionError, a 5000-digit integer ValueError and ``NaN`` or
``Infinity`` are read as numbers. :func:`read_json` checks the file's size before
reading it, the nesting depth before parsing (a pass of bytes methods and numpy),
and every integer's length and every constant as they are parsed, and turns each failure into a :class:`DataError` (or the
error class asked for) naming the file and the limit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gesturefsm import inputfile
from gesturefsm.errors import ConfigError, DataError

MAX_JSON_BYTES = 256 * 2**20  # the largest shared leapjs file is 2.3 MB: a hundred times that
MAX_DEPTH = 64  # leapjs frames nest 5 deep, model cards 4
MAX_NUMBER_CHARS = 64  # digits of an integer (a microsecond timestamp has 16)


class _Limit(ValueError):
    """A limit was hit while parsing (carried out of the json hooks)."""


def _integer(text: str) -> int:
    if len(text) > MAX_NUMBER_CHARS:
        raise _Limit(f"a number of {len(text)} digits (limit {MAX_NUMBER_CHARS})")
    return int(text)


def _constant(name: str):
    raise _Limit(f"{name} is not a number JSON allows")


_NOT_STRUCTURE = bytes(c for c in range(256) if c not in b'"[]{}')


def depth_of(data: bytes) -> int:
    """The deepest bracket nesting outside strings. Escaped backslashes, then escaped quotes
    are dropped, then everything but quotes and brackets (C-speed bytes methods); numpy
    counts what is left, a tenth of the text or less."""
    if b"\\" in data:
        data = data.replace(b"\\\\", b"").replace(b'\\"', b"")
    s = np.frombuffer(data.translate(None, _NOT_STRUCTURE), np.uint8)
    if not len(s):
        return 0
    quote = s == 34
    outside = (np.cumsum(quote, dtype=np.uint8) & 1) == 0  # parity survives uint8 wrap-around
    step = np.where(s == 91, 1, 0) + np.where(s == 123, 1, 0) - np.where(s == 93, 1, 0) - np.where(s == 125, 1, 0)
    return int(np.cumsum(np.where(outside & ~quote, step, 0)).max(initial=0))


def loads(data: bytes | str, file: str, error: type[ConfigError] = DataError, what: str | None = None):
    """Parse JSON text within :data:`MAX_DEPTH` and :data:`MAX_NUMBER_CHARS` (``what`` names the
    document in a syntax error: "card.json is not valid JSON: ...")."""
    raw = data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data
    if len(raw) > MAX_JSON_BYTES:
        raise error(f"{len(raw)} bytes is over the JSON size limit of {MAX_JSON_BYTES}", file)
    deep = depth_of(raw)
    if deep > MAX_DEPTH:
        raise error(f"JSON nested {deep} deep (limit {MAX_DEPTH})", file)
    try:
        text = raw.decode("utf-8") if isinstance(data, bytes) else data
    except UnicodeDecodeError as e:
        raise error(f"not UTF-8 text (byte {e.start})", file) from None
    try:
        # floats keep the C parser (a hook would double the time): a long one is harmless, and one
        # past the double range becomes inf, which every reader's finiteness check refuses
        return json.loads(text, parse_int=_integer, parse_constant=_constant)
    except _Limit as e:
        raise error(f"JSON: {e}", file) from None
    except json.JSONDecodeError as e:
        if what:
            raise error(f"{what} is not valid JSON: {e.msg}", file, e.lineno) from None
        raise error(f"not valid JSON (truncated?): {e.msg} at column {e.colno}", file, e.lineno) from None
    except (RecursionError, ValueError) as e:  # RecursionError cannot happen below MAX_DEPTH; be sure
        raise error(f"not valid JSON: {e}", file) from None


def read_json(
    path: str | Path, error: type[ConfigError] = DataError, max_bytes: int | None = None, what: str | None = None
):
    """The JSON document in ``path``, within the limits above (and ``max_bytes``)."""
    path = Path(path)
    max_bytes = MAX_JSON_BYTES if max_bytes is None else max_bytes
    data = inputfile.read_bytes(path, max_bytes, error, "JSON file")  # a regular file within the limit
    return loads(data, str(path), error, what)
