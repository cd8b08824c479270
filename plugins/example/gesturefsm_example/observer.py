"""The ``csv`` observer: the tool's commanded position each tick as CSV (``--observe csv:run.csv``),
for a spreadsheet."""

from __future__ import annotations

import csv
from pathlib import Path

from gesturefsm.observers import ObserverKind, ObserverSpec


class ToolCsv:
    """Writes ``t, state, x, y, z`` (s, m) of every tick to a CSV file."""

    def __init__(self, path: str):
        self.path = path
        self._file = open(path, "w", newline="")
        self._out = csv.writer(self._file)
        self._out.writerow(["t", "state", "x", "y", "z"])
        self.rows = 0

    def __call__(self, tick) -> None:
        """One row for one tick."""
        self._out.writerow([f"{tick.t:.3f}", tick.state, *(f"{v:.5f}" for v in tick.target)])
        self.rows += 1

    def finish(self) -> str:
        """Close the file; the line telling the user what it holds."""
        self._file.close()
        return f"wrote {self.path} ({self.rows} ticks)"


def _check(spec: ObserverSpec) -> None:
    if Path(spec.file).suffix != ".csv":
        from gesturefsm.errors import ConfigError

        raise ConfigError(f"the csv observer writes a .csv file, got {spec.file!r}", spec.where)


CSV = ObserverKind(lambda spec, run: ToolCsv(spec.file), _check)
