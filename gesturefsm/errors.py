"""Every exception gesturefsm raises on purpose.

Expected outcomes (a gesture not recognised, an IK goal not reached) are status
values, never exceptions. These are for faults: bad files, bad arguments, a device
that is not there. Each names the offender so the CLI can print one line.
"""

from __future__ import annotations

import functools
import struct
import zipfile
import zlib

import yaml


class GesturefsmError(Exception):
    """Base class: the CLI turns any of these into exit code 2 and one line."""


class ConfigError(GesturefsmError):
    """A YAML (or other configuration) file is wrong at a known place."""

    def __init__(self, message: str, file: str | None = None, line: int | None = None):
        self.message = message
        self.file = file
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = self.file or "<input>"
        if self.line is not None:
            where = f"{where}:{self.line}"
        return f"{where}: {self.message}"


class OptionError(ConfigError):
    """A library option has a bad value. It names the option as the library spells it
    (``band``, ``reject_quantile``); the CLI, which owns the flags, says which flag that is."""

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(message)

    def __str__(self) -> str:
        return f"{self.option}: {self.message}"


class DataError(ConfigError):
    """A recording or dataset file cannot be read (truncated, not JSON, wrong shape)."""


class DeviceError(GesturefsmError):
    """A hardware device or its driver bindings are not available."""


class RegistryError(GesturefsmError, KeyError):
    """A name (from YAML or the CLI) is not in the registry it was looked up in."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


# what bad content makes Python and the readers we use raise, beyond the errors we raise on purpose:
# undecodable text (UnicodeDecodeError is a ValueError, as are JSON's errors and a float('x')), bad
# YAML, a truncated or corrupt archive or stream, a number too large, nesting too deep, a file that
# cannot be read. Not TypeError, KeyError, IndexError or AttributeError: those are what our own code
# raises when it is wrong, and a loader that meets content of the wrong shape checks it and says where.
CONTENT_ERRORS = (
    ValueError,
    OverflowError,
    RecursionError,
    EOFError,
    OSError,
    zlib.error,
    struct.error,
    zipfile.BadZipFile,
    yaml.YAMLError,
)


def content_errors(kind: type[ConfigError] = ConfigError, file_arg: int = 0):
    """Decorate a loader: any exception that bad content makes Python raise inside it becomes
    ``kind`` naming the file (argument ``file_arg``), so the CLI prints one line and exits 2.

    The loaders check the shape of what they read (a list where a number is due, a missing
    key) and say where; this is the net under them for what only the reading can find
    (UnicodeDecodeError, zlib.error, a truncated archive). A TypeError, KeyError, IndexError
    or AttributeError is not caught: from a loader that checked its content, it is a bug of
    ours, and a traceback says where it is."""

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(*args, **kw):
            try:
                return fn(*args, **kw)
            except GesturefsmError:
                raise
            except CONTENT_ERRORS as e:
                file = args[file_arg] if len(args) > file_arg else next(iter(kw.values()), None)
                where = None if file is None else str(file)
                if isinstance(e, OSError) and e.strerror:
                    raise kind(f"cannot read: {e.strerror}", where) from None
                raise kind(f"cannot read it: {type(e).__name__}: {str(e)[:80]}", where) from None

        return wrapper

    return deco
