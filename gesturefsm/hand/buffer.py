"""The bounded per-hand memory later stages read (thesis 5.1 "Memory", 300 frames ~ 3-4 s)."""

from __future__ import annotations

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX, N_FEATURES, ProcessedFrame


class RingBuffer:
    """The last ``capacity`` processed frames of one hand, oldest first on read.

    Storage is preallocated: appending copies one feature row, never allocates.
    """

    def __init__(self, capacity: int = 300, n_features: int = N_FEATURES):
        if capacity < 1:
            raise ValueError("capacity must be at least 1")
        self.capacity = capacity
        self.t = np.empty(capacity)
        self.values = np.empty((capacity, n_features))
        self.hand_ids = np.empty(capacity, dtype=np.int64)
        self._next = 0
        self.count = 0

    def append(self, pf: ProcessedFrame) -> None:
        """Keep one processed frame, overwriting the oldest when full."""
        i = self._next
        self.t[i] = pf.t
        self.values[i] = pf.values
        self.hand_ids[i] = pf.hand_id
        self._next = (i + 1) % self.capacity
        self.count = min(self.count + 1, self.capacity)

    def clear(self) -> None:
        """Forget every frame."""
        self._next = 0
        self.count = 0

    def __len__(self) -> int:
        return self.count

    def _order(self, n: int) -> np.ndarray:
        return (self._next - n + np.arange(n)) % self.capacity

    def last(self, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Times ``(n,)`` and feature rows ``(n, F)`` of the newest ``n`` frames, oldest first."""
        n = self.count if n is None else min(n, self.count)
        idx = self._order(n)
        return self.t[idx], self.values[idx]

    def window(self, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """The frames of the last ``seconds`` (relative to the newest frame)."""
        t, v = self.last()
        if len(t) == 0:
            return t, v
        keep = t >= t[-1] - seconds
        return t[keep], v[keep]

    def feature(self, name: str, n: int | None = None) -> np.ndarray:
        """One named feature over the newest ``n`` frames, oldest first."""
        n = self.count if n is None else min(n, self.count)
        return self.values[self._order(n), FEATURE_INDEX[name]]

    def latest(self) -> np.ndarray | None:
        """The newest frame's feature row (F,), or None when empty."""
        return None if self.count == 0 else self.values[(self._next - 1) % self.capacity]


class HandMemory:
    """One :class:`RingBuffer` per side, as the thesis keeps the left and the right hand."""

    def __init__(self, capacity: int = 300):
        self.buffers = {"left": RingBuffer(capacity), "right": RingBuffer(capacity)}

    def add(self, processed: dict[str, ProcessedFrame]) -> None:
        """Append each side's processed frame to that side's buffer."""
        for side, pf in processed.items():
            self.buffers[side].append(pf)

    def __getitem__(self, side: str) -> RingBuffer:
        return self.buffers[side]
