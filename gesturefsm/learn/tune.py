"""A gesture file's thresholds tuned on a dataset (the thesis tuned by hand and grid).

The one coordinate descent of :mod:`gesturefsm.learn.search`, scored by replaying the
dataset's recordings through the rules: every candidate is a re-parsed gesture file,
so a tuned file is always one ``gesturefsm check`` accepts. Recordings of independent
frames (one pose a file, each frame judged alone) are scored in one vectorised pass.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

from gesturefsm.hand.features import I_CONF
from gesturefsm.learn.evaluate import Prepared, evaluate_deterministic, frames_of, static_accuracy_independent
from gesturefsm.learn.search import SearchResult, coordinate_descent
from gesturefsm.recognize.rules.deterministic import StaticRules
from gesturefsm.recognize.rules.gestureset import GestureSet, parse_gestures
from gesturefsm.recognize.rules.thresholds import Threshold


class _Accuracy:
    """Frame accuracy of a raw gesture file on the dataset (picklable: it goes to workers)."""

    def __init__(self, data: list[Prepared], file: str, side: str):
        self.data, self.file, self.side = data, file, side
        self.independent = all(ind for d in data for _, _, ind, _ in d.frames)
        if self.independent:
            self.x, self.truth = frames_of(data, side)

    def __call__(self, raw: dict) -> float:
        gs = parse_gestures(raw, self.file)
        if self.independent:
            conf_ok = self.x[:, I_CONF] >= gs.min_confidence
            return static_accuracy_independent(StaticRules(gs), self.x, self.truth, conf_ok)
        return evaluate_deterministic(gs, self.data, self.side).accuracy


class StreamScorer:
    """Scores candidates by replaying the dataset; a threshold's values in worker processes
    when there is a pool (each candidate is an independent run)."""

    def __init__(self, accuracy: _Accuracy, pool=None, workers: int = 1):
        self.accuracy, self.pool, self.workers = accuracy, pool, workers

    def baseline(self, raw: dict) -> float:
        """The starting file's accuracy."""
        return self.accuracy(raw)

    def scores(self, raw: dict, threshold: Threshold, values: Sequence[float]) -> list[float]:
        """The accuracy of ``raw`` with ``threshold`` at each value."""
        cands = []
        for v in values:
            cand = copy.deepcopy(raw)
            threshold.set(cand, v)
            cands.append(cand)
        if self.pool is None:
            return [self.accuracy(c) for c in cands]
        # one chunk a worker: the scorer (with the data) travels once a worker, not once a candidate
        chunk = max(1, -(-len(cands) // self.workers))
        return list(self.pool.map(self.accuracy, cands, chunksize=chunk))

    def allowed(self, raw: dict, threshold: Threshold, value: float) -> bool:
        """Every improvement is taken."""
        return True

    def take(self, threshold: Threshold, value: float) -> None:
        """Nothing to keep: each candidate is parsed afresh."""


def tune(
    gs: GestureSet, data: list[Prepared], passes: int = 2, side: str = "right", workers: int = 1, progress=None
) -> SearchResult:
    """Best thresholds for ``data`` by coordinate descent; returns the tuned raw file.

    The candidates of one threshold are independent runs: with ``workers`` > 1 they
    are scored in worker processes (the scorer, with the data, goes to each worker's task).
    ``progress(done, total, note)`` is called after each threshold (total: every pass's).
    """
    accuracy = _Accuracy(data, gs.path, side)
    pool = None
    if workers > 1 and not accuracy.independent:  # independent frames score in one vectorised pass
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers)
    try:
        return coordinate_descent(
            gs.raw, StreamScorer(accuracy, pool, workers), passes, progress=progress, score_name="accuracy"
        )
    finally:
        if pool:
            pool.shutdown()
