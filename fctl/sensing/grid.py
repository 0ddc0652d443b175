"""Pairs of robots near each other, found through a uniform grid instead of all N^2 pairs.

One grid serves every pairwise search: the safety check's close pairs (``close_pairs``) and the
sensors that measure other robots (the neighbour list, ``range``, ``bearing``, ``relpos``).
Robots are bucketed into square cells; a pair can be closer than a cell only if its robots sit
in the same or adjacent cells, so only those are candidates: O(N * neighbours per cell) for a
team spread over the plane. Typical use::

    i, j = ordered_pairs(xy, reach)   # every (i, j), i != j, closer than reach, and some more
    d = np.hypot(*(xy[j] - xy[i]).T)  # then the exact test, pair by pair, as the dense code
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray

IntArray = NDArray[np.int64]

# robots: below this, all pairs cost less than building the grid (and the dense code stays).
GRID_FROM = 256
# A cell a little wider than the reach, so that a pair exactly ``reach`` apart cannot land two
# cells apart through the rounding of x / cell.
_SLACK = 1e-9


def _empty() -> tuple[IntArray, IntArray]:
    return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)


def adjacent_pairs(xy: FloatArray, cell: float) -> tuple[IntArray, IntArray]:
    """Every pair (i < j) of rows of ``xy`` in the same or adjacent cells of side ``cell``,
    each once: all pairs closer than ``cell`` are among them (in no particular order)."""
    n = len(xy)
    if n < 2:
        return _empty()
    c = np.floor(xy / cell).astype(np.int64)
    c -= c.min(axis=0)
    width = int(c[:, 1].max()) + 3
    key = c[:, 0] * width + c[:, 1]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    parts_i, parts_j = [], []
    # Half of the 3x3 neighbourhood (plus the cell itself) finds each pair once. The robots are
    # taken in cell order: the keys looked up are then sorted too, and searchsorted walks its
    # array once instead of jumping about it (a third of a 10,000-robot safety check).
    for dx, dy in ((0, 0), (0, 1), (1, -1), (1, 0), (1, 1)):
        want = sorted_key + (dx * width + dy)
        lo = np.searchsorted(sorted_key, want, side="left")
        hi = np.searchsorted(sorted_key, want, side="right")
        counts = hi - lo
        total = int(counts.sum())
        if total == 0:
            continue
        ii = np.repeat(order, counts)
        starts = np.repeat(lo - np.cumsum(counts) + counts, counts)
        jj = order[starts + np.arange(total)]
        if (dx, dy) == (0, 0):
            keep = ii < jj
            ii, jj = ii[keep], jj[keep]
        parts_i.append(ii)
        parts_j.append(jj)
    if not parts_i:
        return _empty()
    i = np.concatenate(parts_i)
    j = np.concatenate(parts_j)
    return np.minimum(i, j), np.maximum(i, j)


def ordered_pairs(xy: FloatArray, reach: float) -> tuple[IntArray, IntArray]:
    """Every ordered pair (i, j), i != j, whose centres are at most ``reach`` apart (and some
    farther ones), sorted by i then j: the order ``np.nonzero`` gives an (N, N) mask, so a
    sensor that keeps the pairs passing its exact test meets them, and draws for them, in the
    order its dense code does."""
    n = len(xy)
    if not np.isfinite(reach):  # no finite reach: every pair is a candidate
        i, j = np.nonzero(~np.eye(n, dtype=bool))
        return i.astype(np.int64), j.astype(np.int64)
    a, b = adjacent_pairs(xy, reach * (1.0 + _SLACK) + _SLACK)
    key = np.concatenate([a * n + b, b * n + a])
    key.sort()
    return key // n, key % n
