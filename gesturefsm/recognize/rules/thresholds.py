"""A gesture file's tunable thresholds, each addressed one typed way.

The thresholds a search may move (``gesturefsm tune``, ``gesturefsm calibrate``) and a
person may change while the loop runs (the dashboard's configuration page) are the
same ones: ``min_confidence``, the ``on`` of each open and touch latch, and the bound
of each static gesture's ``when`` condition. A :class:`Threshold` names one by its
place in the parsed YAML; it reads and sets that place, shows a name people read
(``open.index.on``, ``pinch.when[0].above``) and a live-setting key
(``gestures:latches/open/index/on``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.hand.frame import FINGERS

LATCH_GRID = np.round(np.arange(0.30, 0.99, 0.02), 2)  # finger opening, 0..1
TOUCH_GRID = np.round(np.arange(0.08, 0.40, 0.01), 2)  # normalised fingertip distance
CONFIDENCE_GRID = np.round(np.arange(0.0, 0.61, 0.05), 2)
KEY_PREFIX = "gestures:"


@dataclass(frozen=True)
class Threshold:
    """One tunable threshold: its path of keys and indices in a raw gesture file."""

    path: tuple

    @classmethod
    def every(cls, raw: dict) -> list[Threshold]:
        """Every tunable threshold of a raw gesture file, in search order: ``min_confidence``, the
        open latches' ``on`` (finger order), the touch latches', each ``when`` bound."""
        latches = raw.get("latches", {})
        out = [cls(("min_confidence",))]
        out += [cls(("latches", "open", f, "on")) for f in FINGERS if f in latches.get("open", {})]
        out += [cls(("latches", "touch", k, "on")) for k in latches.get("touch", {})]
        for i, g in enumerate(raw.get("static", [])):
            for j, cond in enumerate(g.get("when", [])):
                out.append(cls(("static", i, "when", j, "above" if "above" in cond else "below")))
        return out

    @classmethod
    def from_key(cls, key: str) -> Threshold:
        """The threshold of a live-setting key (``gestures:latches/open/index/on``)."""
        if not key.startswith(KEY_PREFIX):
            raise KeyError(f"not a gesture threshold's key: {key!r}")
        return cls(tuple(int(p) if p.isdigit() else p for p in key[len(KEY_PREFIX) :].split("/")))

    @property
    def key(self) -> str:
        """The live-setting key the dashboard and saved settings use."""
        return KEY_PREFIX + "/".join(str(p) for p in self.path)

    @property
    def is_confidence(self) -> bool:
        """Whether this is the file's ``min_confidence`` (no latch, no hysteresis band)."""
        return self.path == ("min_confidence",)

    def label(self, raw: dict) -> str:
        """The name people read: ``open.index.on``, ``pinch.when[0].above``, ``min_confidence``."""
        if self.path[0] == "static":
            return f"{raw['static'][self.path[1]]['name']}.when[{self.path[3]}].{self.path[4]}"
        return ".".join(str(k) for k in (self.path[1:] or self.path))

    def present(self, raw: dict) -> bool:
        """Whether ``raw`` sets it (a file may leave ``min_confidence`` to its default)."""
        return self.path[0] in raw

    def get(self, raw: dict, default=None):
        """Its value in ``raw`` (``default`` where the file leaves it out)."""
        if not self.present(raw):
            return default
        node = raw
        for k in self.path:
            node = node[k]
        return node

    def set(self, raw: dict, value: float) -> None:
        """Set it in ``raw`` (in place), moving the latch's ``off`` with it: the hysteresis band
        keeps its width and sign."""
        if self.is_confidence:
            raw["min_confidence"] = float(value)
            return
        node = raw
        for k in self.path[:-1]:
            node = node[k]
        key = self.path[-1]
        gap = node[key] - node.get("off", node[key])
        node[key] = float(value)
        node["off"] = float(round(value - gap, 4))

    def grid(self, current: float) -> np.ndarray:
        """The values a search tries: a fixed grid for latches and confidence, a band around the
        current value for a ``when`` bound (its feature may have any scale)."""
        if self.is_confidence:
            return CONFIDENCE_GRID
        if self.path[0] == "static":
            return np.round(current + np.linspace(-0.5, 0.5, 21), 3)
        return TOUCH_GRID if self.path[1] == "touch" else LATCH_GRID
