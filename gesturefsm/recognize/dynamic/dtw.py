"""Distances between multichannel series: exact banded DTW in C (dtaidistance), its numpy
reference, fastdtw, Euclidean.

The point cost is the Euclidean distance between samples and a path costs the sum
of its point costs (thesis listing 3.1). ``band`` is the Sakoe-Chiba window as a
fraction of the length: sample i may only meet samples j with |i - j| <= band * L.

:func:`dtw_many` runs dtaidistance's C dynamic programme (``dtw_cc.distance_ndim``,
the call ``dtw_ndim.distance(use_c=True)`` ends in) with ``inner_dist="euclidean"``,
so that a path's cost is the sum of Euclidean point costs, not the square root of
a sum of squares, and with ``window = w + 1`` because dtaidistance keeps cells with
|i - j| < window. Its distances equal :func:`dtw_reference`'s to 1e-9
(tests/test_dtw_c.py, on guinevere's recordings). dtaidistance's own
``use_pruning`` bounds the cost by ``ub_euclidean``, which is an upper bound only
for squared point costs: with ours it prunes true neighbours, so it is not used;
its ``max_dist`` (give up once every cell of a row is beyond it) is exact and is.

:func:`dtw_reference` runs the dynamic programme row by row in numpy for all
templates together. Within a row, D[j] = min(a[j], D[j-1] + c[j]) is a min-plus
scan that closes in numpy: with S the running sum of c, D = S + running_min(a - S).
It is the reference the C path is tested against, and what runs when dtaidistance's
C extension is missing (said once on stderr).

:class:`TemplateIndex` finds the k nearest templates exactly: LB_Keogh lower bounds
(Keogh and Ratanamahatana 2005) order the templates, and DTW runs only for those
whose bound could still beat the k-th best. The bounds are taken on the series
projected on their first principal axes: a projection with orthonormal rows
shortens every point distance, so the bound stays a bound of the full DTW, at a
fraction of the cost of the full-width one (bench/dtw.py measures both).

``fastdtw`` (the thesis's choice) is approximate, and in pure Python slow for
series this short; it is here to compare against (bench/dynamic_methods.py) and
comes with the ``thesis`` extra.
"""

from __future__ import annotations

import bisect
import sys

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from gesturefsm.errors import OptionError
from gesturefsm.registry import Registry

try:  # dtaidistance imports without its C extension and then runs in pure Python
    from dtaidistance import dtw as _dtai
    from dtaidistance import dtw_cc as _dtw_cc
except ImportError:
    _dtai = _dtw_cc = None

BIG = 1e30
_said_no_c = False


def c_library() -> bool:
    """Whether dtaidistance's C DTW is importable; when it is not, say so once on stderr."""
    global _said_no_c
    if _dtw_cc is not None:
        return True
    if not _said_no_c:
        _said_no_c = True
        print(
            "gesturefsm: dtaidistance's C library is missing; DTW runs in numpy, several times slower "
            "(pip install --force-reinstall dtaidistance)",
            file=sys.stderr,
        )
    return False


def window(length: int, band: float | None) -> int:
    """The band half-width in samples (``None`` or >= 1: no band)."""
    if band is None or band >= 1:
        return length - 1
    return max(1, int(round(band * length)))


def point_costs(query: np.ndarray, templates: np.ndarray, w: int) -> np.ndarray:
    """Point costs inside the band, ``(N, L, 2w+1)``: entry [n, i, k] is ||q_i - x_n,(i-w+k)||
    (BIG outside the series). Differences, not |q|^2 + |x|^2 - 2 q.x, which loses the
    digits of near points to cancellation (1e-6 on a distance of 6)."""
    n, length, _ = templates.shape
    j = np.arange(length)[:, None] + np.arange(-w, w + 1)[None]  # (L, 2w+1) columns
    inside = (j >= 0) & (j < length)
    diff = templates[:, np.clip(j, 0, length - 1)] - query[None, :, None]  # (N, L, 2w+1, D)
    return np.where(inside, np.sqrt(np.einsum("nlkd,nlkd->nlk", diff, diff)), BIG)


def dtw_reference(query: np.ndarray, templates: np.ndarray, band: float | None = 0.1) -> np.ndarray:
    """Exact DTW distance from ``query`` (L, D) to each of ``templates`` (N, L, D), equal lengths,
    in numpy: the reference the C path must equal."""
    templates = _as_templates(query, templates)
    n, length, _ = templates.shape
    if n == 0:
        return np.zeros(0)
    w = window(length, band)
    c = point_costs(np.asarray(query, float), templates, w)
    valid = c[0] < BIG  # (L, 2w+1): j = i - w + k inside 0..L-1
    # row 0: only j >= 0 exist, D[0, j] = sum of c[0, 0..j]
    row = np.where(valid[0], c[:, 0, :], 0.0)
    d = np.where(valid[0], np.cumsum(row, axis=1), BIG)
    for i in range(1, length):
        ci = np.where(valid[i], c[:, i, :], 0.0)
        # predecessors in row i-1: column j-1 is offset k, column j is offset k+1
        up = np.concatenate([d[:, 1:], np.full((n, 1), BIG)], axis=1)
        a = np.where(valid[i], ci + np.minimum(d, up), BIG)
        s = np.cumsum(ci, axis=1)
        d = s + np.minimum.accumulate(a - s, axis=1)
        d = np.where(valid[i] & (d < BIG / 2), d, BIG)
    return d[:, w].copy()  # row L-1, column L-1


def _as_templates(query: np.ndarray, templates: np.ndarray) -> np.ndarray:
    templates = np.asarray(templates, float)
    if templates.ndim == 2:
        templates = templates[None]
    if np.shape(query) != templates.shape[1:]:
        raise ValueError(f"query {np.shape(query)} and templates {templates.shape[1:]} differ in shape")
    return templates


def _c_settings(length: int, band: float | None) -> dict:
    """dtaidistance's C keyword arguments for our band and point cost (``max_dist`` 0: none)."""
    return _dtai.DTWSettings(window=window(length, band) + 1, inner_dist="euclidean").c_kwargs()


def dtw_many(query: np.ndarray, templates: np.ndarray, band: float | None = 0.1) -> np.ndarray:
    """Exact DTW distance from ``query`` (L, D) to each of ``templates`` (N, L, D), equal lengths:
    dtaidistance's C DTW, or :func:`dtw_reference` without it."""
    templates = _as_templates(query, templates)
    if not c_library():
        return dtw_reference(query, templates, band)
    q = np.ascontiguousarray(query, dtype=float)
    kw = _c_settings(templates.shape[1], band)
    return np.array([_dtw_cc.distance_ndim(q, np.ascontiguousarray(t), **kw) for t in templates])


class TemplateIndex:
    """Templates (N, L, D) made ready for exact k-nearest queries: the C settings of the band and
    the templates projected on their first ``axes`` principal axes for the lower bounds."""

    def __init__(self, templates: np.ndarray, band: float | None = 0.1, axes: int = 8):
        self.source = templates  # what it was built from, so that a holder can tell it is stale
        self.templates = np.ascontiguousarray(templates, dtype=float)
        self.band = band
        n, length, width = self.templates.shape
        self.w = window(length, band)
        self.c = c_library()
        self.settings = _c_settings(length, band) if self.c else {}
        self.axes = None
        if n and axes < width:
            frames = self.templates.reshape(-1, width)
            _, _, vt = np.linalg.svd(frames - frames.mean(0), full_matrices=False)
            self.axes = np.ascontiguousarray(vt[:axes].T)  # (D, axes), orthonormal columns
        self.projected = self.templates if self.axes is None else np.ascontiguousarray(self.templates @ self.axes)

    def lower_bounds(self, query: np.ndarray) -> np.ndarray:
        """LB_Keogh of every template on the projected series: never above its exact DTW."""
        qp = query if self.axes is None else query @ self.axes
        lo, hi = envelope(qp, self.w)
        # how far outside [lo, hi] a sample lies is |x - centre| - radius, when positive
        a = self.projected - (hi + lo) / 2
        np.abs(a, out=a)
        a -= (hi - lo) / 2
        np.maximum(a, 0.0, out=a)
        # einsum, not (a * a).sum(2): numpy's reduction over a short last axis is 4x slower
        return np.sqrt(np.einsum("nlp,nlp->nl", a, a)).sum(1)

    def _distances(self, q: np.ndarray, take: np.ndarray, worst: float) -> np.ndarray:
        if not self.c:
            return dtw_reference(q, self.templates[take], self.band)
        # max_dist: C gives up (inf) once a whole row is beyond the k-th best, which then cannot enter
        self.settings["max_dist"] = worst
        return np.array([_dtw_cc.distance_ndim(q, self.templates[i], **self.settings) for i in take])

    def nearest(self, query: np.ndarray, k: int = 1) -> tuple[np.ndarray, np.ndarray, int]:
        """The ``k`` nearest templates by exact DTW: (indices, distances, how many DTWs were run).

        Templates are visited in order of their lower bound; once the next bound is no
        better than the k-th best distance found, no unvisited template can enter. C runs
        one template at a time (each bounded by the k-th best so far); numpy, whose cost
        is per row of the programme, 24 at a time.
        """
        q = np.ascontiguousarray(query, dtype=float)
        n = len(self.templates)
        k = min(k, n)
        lb = self.lower_bounds(q) * (1.0 - 1e-9)  # the projection's rounding must not lift a bound
        order = np.argsort(lb, kind="stable")
        batch = 1 if self.c else 24
        best_d: list[float] = []
        best_i: list[int] = []
        done = 0
        while done < n:
            full = len(best_d) >= k
            if full and lb[order[done]] >= best_d[-1]:
                break
            take = order[done : done + batch]
            for i, d in zip(take, self._distances(q, take, best_d[-1] if full else 0.0)):  # 0: no limit yet
                if len(best_d) < k or d < best_d[-1]:
                    at = bisect.bisect_right(best_d, d)
                    best_d.insert(at, float(d))
                    best_i.insert(at, int(i))
                    del best_d[k:], best_i[k:]
            done += len(take)
        return np.array(best_i, int), np.array(best_d), done


def envelope(query: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Running min and max of the query over +-w samples, per channel."""
    size = 2 * w + 1
    return (
        minimum_filter1d(query, size, axis=0, mode="nearest"),
        maximum_filter1d(query, size, axis=0, mode="nearest"),
    )


def lb_keogh(query: np.ndarray, templates: np.ndarray, band: float | None = 0.1) -> np.ndarray:
    """A lower bound of :func:`dtw_many` per template at full width: every template sample must meet
    some query sample inside the band, and is at least as far as it lies outside the band's envelope."""
    w = window(templates.shape[1], band)
    lo, hi = envelope(query, w)
    excess = np.maximum(templates - hi, 0.0) + np.maximum(lo - templates, 0.0)
    return np.sqrt(np.einsum("nld,nld->nl", excess, excess)).sum(1)


def nearest(
    query: np.ndarray, templates: np.ndarray, k: int = 1, band: float | None = 0.1
) -> tuple[np.ndarray, np.ndarray, int]:
    """The ``k`` nearest templates by exact DTW: (indices, distances, how many DTWs were run); a
    :class:`TemplateIndex` built for one query (keep one to query the same templates again)."""
    return TemplateIndex(templates, band).nearest(query, k)


def euclidean_many(query: np.ndarray, templates: np.ndarray) -> np.ndarray:
    """Sum over samples of the point distance, no warping (the thesis's "Euclidean" method)."""
    diff = np.asarray(templates, float) - query[None]
    return np.sqrt(np.einsum("nld,nld->nl", diff, diff)).sum(1)


def fastdtw_many(query: np.ndarray, templates: np.ndarray, radius: int = 1) -> np.ndarray:
    """``fastdtw`` (approximate) to each template, with the same point cost; it comes with the
    ``thesis`` extra, and without it :class:`OptionError` says how to install it."""
    try:
        from fastdtw import fastdtw
    except ImportError:
        raise OptionError("distance", "fastdtw is not installed: pip install 'gesturefsm[thesis]'") from None
    from scipy.spatial.distance import euclidean

    return np.array([fastdtw(query, t, radius=radius, dist=euclidean)[0] for t in templates])


# the distances a dynamic model may compare with: name -> f(query, templates, band) -> (N,) distances
DISTANCES: Registry = Registry("distance")
DISTANCES.register("dtw", dtw_many)
DISTANCES.register("fastdtw", lambda query, templates, band: fastdtw_many(query, templates))
DISTANCES.register("euclidean", lambda query, templates, band: euclidean_many(query, templates))
