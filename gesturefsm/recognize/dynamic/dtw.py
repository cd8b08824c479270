"""Distances between multichannel series: exact banded DTW over many templates at once, fastdtw, Euclidean.

The point cost is the Euclidean distance between samples and a path costs the sum
of its point costs (thesis listing 3.1). ``band`` is the Sakoe-Chiba window as a
fraction of the length: sample i may only meet samples j with |i - j| <= band * L.

:func:`dtw_many` runs the dynamic programme row by row for all templates together.
Within a row, D[j] = min(a[j], D[j-1] + c[j]) is a min-plus scan that closes in
numpy: with S the running sum of c, D = S + running_min(a - S). So a query against
N templates costs L numpy steps over (N, 2w+1) arrays, not N * L * L Python steps.

:func:`nearest` finds the k nearest templates exactly, but computes DTW only for
the templates whose LB_Keogh lower bound could still beat the k-th best
(Keogh and Ratanamahatana 2005), which is what makes each-with-each live.

``fastdtw`` (the thesis's choice) is approximate, and in pure Python slow for
series this short; it is here to compare against (bench/dynamic_methods.py).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from gesturefsm.registry import Registry

BIG = 1e30


def window(length: int, band: float | None) -> int:
    """The band half-width in samples (``None`` or >= 1: no band)."""
    if band is None or band >= 1:
        return length - 1
    return max(1, int(round(band * length)))


def point_costs(query: np.ndarray, templates: np.ndarray, w: int) -> np.ndarray:
    """Point costs inside the band, ``(N, L, 2w+1)``: entry [n, i, k] is ||q_i - x_n,(i-w+k)||
    (BIG outside the series). Squared distances come from one matrix product."""
    n, length, _ = templates.shape
    q2 = np.einsum("ld,ld->l", query, query)
    t2 = np.einsum("nld,nld->nl", templates, templates)
    sq = q2[None, :, None] + t2[:, None, :] - 2.0 * np.matmul(query[None], templates.transpose(0, 2, 1))
    j = np.arange(length)[:, None] + np.arange(-w, w + 1)[None]  # (L, 2w+1) columns
    inside = (j >= 0) & (j < length)
    band = sq[:, np.arange(length)[:, None], np.clip(j, 0, length - 1)]
    return np.where(inside, np.sqrt(np.maximum(band, 0.0)), BIG)


def dtw_many(query: np.ndarray, templates: np.ndarray, band: float | None = 0.1) -> np.ndarray:
    """Exact DTW distance from ``query`` (L, D) to each of ``templates`` (N, L, D), equal lengths."""
    templates = np.asarray(templates, float)
    if templates.ndim == 2:
        templates = templates[None]
    n, length, _ = templates.shape
    if query.shape != templates.shape[1:]:
        raise ValueError(f"query {query.shape} and templates {templates.shape[1:]} differ in shape")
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


def envelope(query: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Running min and max of the query over +-w samples, per channel."""
    size = 2 * w + 1
    return (
        minimum_filter1d(query, size, axis=0, mode="nearest"),
        maximum_filter1d(query, size, axis=0, mode="nearest"),
    )


def lb_keogh(query: np.ndarray, templates: np.ndarray, band: float | None = 0.1) -> np.ndarray:
    """A lower bound of :func:`dtw_many` per template: every template sample must meet some query
    sample inside the band, and is at least as far as it lies outside the band's envelope."""
    w = window(templates.shape[1], band)
    lo, hi = envelope(query, w)
    excess = np.maximum(templates - hi, 0.0) + np.maximum(lo - templates, 0.0)
    return np.sqrt(np.einsum("nld,nld->nl", excess, excess)).sum(1)


def nearest(
    query: np.ndarray, templates: np.ndarray, k: int = 1, band: float | None = 0.1, batch: int = 24
) -> tuple[np.ndarray, np.ndarray, int]:
    """The ``k`` nearest templates by exact DTW: (indices, distances, how many DTWs were run).

    Templates are visited in order of their lower bound; once the next bound is no
    better than the k-th best distance found, no unvisited template can enter.
    """
    n = len(templates)
    k = min(k, n)
    lb = lb_keogh(query, templates, band)
    order = np.argsort(lb, kind="stable")
    best_d = np.empty(0)
    best_i = np.empty(0, int)
    done = 0
    while done < n:
        if len(best_d) >= k and lb[order[done]] >= best_d[k - 1]:
            break
        take = order[done : done + batch]
        d = dtw_many(query, templates[take], band)
        best_d = np.concatenate([best_d, d])
        best_i = np.concatenate([best_i, take])
        keep = np.argsort(best_d, kind="stable")[:k]
        best_d, best_i = best_d[keep], best_i[keep]
        done += len(take)
    return best_i, best_d, done


def euclidean_many(query: np.ndarray, templates: np.ndarray) -> np.ndarray:
    """Sum over samples of the point distance, no warping (the thesis's "Euclidean" method)."""
    diff = np.asarray(templates, float) - query[None]
    return np.sqrt(np.einsum("nld,nld->nl", diff, diff)).sum(1)


def fastdtw_many(query: np.ndarray, templates: np.ndarray, radius: int = 1) -> np.ndarray:
    """``fastdtw`` (approximate) to each template, with the same point cost."""
    from fastdtw import fastdtw
    from scipy.spatial.distance import euclidean

    return np.array([fastdtw(query, t, radius=radius, dist=euclidean)[0] for t in templates])


# the distances a dynamic model may compare with: name -> f(query, templates, band) -> (N,) distances
DISTANCES: Registry = Registry("distance")
DISTANCES.register("dtw", dtw_many)
DISTANCES.register("fastdtw", lambda query, templates, band: fastdtw_many(query, templates))
DISTANCES.register("euclidean", lambda query, templates, band: euclidean_many(query, templates))
