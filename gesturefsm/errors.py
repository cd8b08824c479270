"""Every exception gesturefsm raises on purpose.

Expected outcomes (a gesture not recognised, an IK goal not reached) are status
values, never exceptions. These are for faults: bad files, bad arguments, a device
that is not there. Each names the offender so the CLI can print one line.
"""

from __future__ import annotations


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


class DataError(ConfigError):
    """A recording or dataset file cannot be read (truncated, not JSON, wrong shape)."""


class DeviceError(GesturefsmError):
    """A hardware device or its driver bindings are not available."""


class RegistryError(GesturefsmError, KeyError):
    """A name (from YAML or the CLI) is not in the registry it was looked up in."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])
