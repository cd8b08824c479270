"""The ``log`` observer: every tick as a JSON line (``--log run.jsonl``), so a run can be read
and compared after the fact.

A line holds the tick's time, machine state, recognitions, events and triggers, the robot's
target, tool and joints, the safety state and the notes; a tick at which the simulated operator
noted something (a step done, a step given up after its patience) carries it as ``operator``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gesturefsm.observers import ObservedRun, ObserverKind, ObserverSpec


class TickLog:
    """Writes each tick of a run to ``path`` as one JSON line."""

    def __init__(self, path: str, operator=None):
        """``operator``: the simulated operator whose notes the lines carry (None: no operator)."""
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.operator = operator
        self._out = open(path, "w")
        self._noted = 0
        self._failed: str | None = None  # why the file could not be written (the run goes on)

    def __call__(self, tick) -> None:
        """Write one tick."""
        row = log_row(tick)
        log = getattr(self.operator, "log", None)
        if log is not None and len(log) > self._noted:
            row["operator"] = [text for _, text in log[self._noted :]]
            self._noted = len(log)
        if self._failed is not None:
            return
        try:
            self._out.write(json.dumps(row) + "\n")
        except OSError as e:  # a full disk: the run goes on, and is told at its end
            self._failed = e.strerror or str(e)

    def finish(self) -> None:
        """Close the file (a log is asked for by name: nothing to tell); one that could not be
        written is a one-line error naming it."""
        try:
            self._out.close()
        except OSError as e:
            self._failed = self._failed or e.strerror or str(e)
        if self._failed is not None:
            from gesturefsm.errors import ConfigError

            raise ConfigError(f"{self.path}: cannot write the log: {self._failed}", "--log")


def log_row(tick) -> dict:
    """One tick as the JSON-ready row a log line holds (positions and joints to 5 decimals)."""
    return {
        "t": round(tick.t, 4),
        "state": tick.state,
        "tops": tick.tops,
        "status": tick.status,
        "events": [[e.kind, e.gesture, e.side, round(e.held_s, 2)] for e in tick.events],
        "triggers": tick.triggers,
        "target": np.round(tick.target, 5).tolist(),
        "tool": np.round(tick.tool, 5).tolist(),
        "q": np.round(tick.q, 5).tolist(),
        "safety": tick.safety,
        "notes": tick.notes,
    }


def _open(spec: ObserverSpec, run: ObservedRun) -> TickLog:
    return TickLog(spec.file, run.operator)


OBSERVER = ObserverKind(_open)  # the entry point gesturefsm.observers:log
