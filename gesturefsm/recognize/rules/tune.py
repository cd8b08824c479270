"""Grid search of a gesture file's thresholds on a dataset (the thesis tuned by hand and grid).

Coordinate descent: each threshold in turn is set to the best value of its grid
with the others fixed, for a few passes. Every candidate is a re-parsed gesture
file, so a tuned file is always one ``gesturefsm check`` accepts.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from gesturefsm.hand.features import I_CONF
from gesturefsm.hand.frame import FINGERS
from gesturefsm.recognize.rules.deterministic import StaticRules
from gesturefsm.recognize.evaluate import Prepared, evaluate_deterministic, frames_of, static_accuracy_independent
from gesturefsm.recognize.rules.gestureset import GestureSet, parse_gestures

GRID = np.round(np.arange(0.30, 0.99, 0.02), 2)
TOUCH_GRID = np.round(np.arange(0.08, 0.40, 0.01), 2)


@dataclass
class TuneResult:
    """A tuning's outcome: the tuned raw gesture file, the score before and after, the changed values."""

    raw: dict
    before: float
    after: float
    changes: dict


CONF_GRID = np.round(np.arange(0.0, 0.61, 0.05), 2)


def thresholds(raw: dict) -> list[tuple[str, ...]]:
    """The paths of a raw gesture file's tunable thresholds: ``min_confidence``, the open and touch
    latches' ``on``, each static condition's bound."""
    out = [("min_confidence",)] + [
        ("latches", "open", f, "on") for f in FINGERS if f in raw.get("latches", {}).get("open", {})
    ]
    touch = raw.get("latches", {}).get("touch", {})
    out += [("latches", "touch", k, "on") for k in touch]
    for i, g in enumerate(raw.get("static", [])):
        for j, cond in enumerate(g.get("when", [])):
            out.append(("static", i, "when", j, "above" if "above" in cond else "below"))
    return out


def label(raw: dict, path: tuple) -> str:
    """A threshold's name as people read it: ``open.index.on``, ``pinch.when[0].above``."""
    if path[0] == "static":
        return f"{raw['static'][path[1]]['name']}.when[{path[3]}].{path[4]}"
    return ".".join(str(k) for k in (path[1:] or path))


def get_value(raw: dict, path: tuple):
    """The value at ``path`` (keys and indices) in a raw gesture file."""
    for k in path:
        raw = raw[k]
    return raw


def set_value(raw: dict, path: tuple, value: float) -> None:
    """Set one threshold of a raw gesture file, moving its ``off`` with it (the band keeps its width)."""
    if path == ("min_confidence",):
        raw["min_confidence"] = float(value)
        return
    node = get_value(raw, path[:-1])
    key = path[-1]
    old_on, old_off = node[key], node.get("off", node[key])
    gap = old_on - old_off  # keep the hysteresis band's width (and sign)
    node[key] = float(value)
    node["off"] = float(round(value - gap, 4))


def _grid(path, current):
    if path == ("min_confidence",):
        return CONF_GRID
    if path[0] == "static":  # a free feature: search around its current value
        return np.round(current + np.linspace(-0.5, 0.5, 21), 3)
    return TOUCH_GRID if path[1] == "touch" else GRID


class _Scorer:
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


_SCORER: "_Scorer | None" = None


def _init_worker(scorer: "_Scorer") -> None:
    global _SCORER
    _SCORER = scorer


def _score_in_worker(raw: dict) -> float:
    return _SCORER(raw)


def tune(
    gs: GestureSet, data: list[Prepared], passes: int = 2, side: str = "right", workers: int = 1, progress=None
) -> TuneResult:
    """Best thresholds for ``data`` by coordinate descent; returns the tuned raw file.

    The candidates of one threshold are independent runs: with ``workers`` > 1 they
    are scored in worker processes (the data goes to each worker once).
    ``progress(done, total, note)`` is called after each threshold (total: every pass's).
    """
    score = _Scorer(data, gs.path, side)
    pool = None
    if workers > 1 and not score.independent:  # independent frames score in one vectorised pass
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(score,))
    raw = copy.deepcopy(gs.raw)
    best = before = score(raw)
    try:
        steps = len(thresholds(raw))
        if progress is not None:
            progress(0, passes * steps, "")
        for n in range(passes):
            improved = False
            for i, path in enumerate(thresholds(raw)):
                current = get_value(raw, path) if path[0] in raw else None
                cands = []
                for v in _grid(path, current if current is not None else 0.0):
                    if v != current:
                        cand = copy.deepcopy(raw)
                        set_value(cand, path, v)
                        cands.append(cand)
                scores = list(pool.map(_score_in_worker, cands)) if pool else [score(c) for c in cands]
                for cand, sc in zip(cands, scores):  # first best wins, as in the sequential order
                    if sc > best + 1e-9:
                        best, raw, improved = sc, cand, True
                if progress is not None:
                    progress(n * steps + i + 1, passes * steps, f"pass {n + 1}, accuracy {best:.1%}")
            if not improved:
                if progress is not None:  # converged early: the passes left are not needed
                    progress(passes * steps, passes * steps, f"converged, accuracy {best:.1%}")
                break
    finally:
        if pool:
            pool.shutdown()

    def value(r, p):
        return r.get(p[0], gs.min_confidence) if p == ("min_confidence",) else get_value(r, p)

    changes = {
        label(raw, p): (value(gs.raw, p), value(raw, p)) for p in thresholds(raw) if value(gs.raw, p) != value(raw, p)
    }
    return TuneResult(raw, before, best, changes)
