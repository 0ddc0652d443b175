"""First hits of horizontal rays in one layer of planar shapes: the numpy reference.

A ray runs from (sx, sy) to (ex, ey); its hit is the least fraction t in [0, 1] at which it
meets a primitive it can hit (``fctl.world2d.shapes``: one-sided edges and circles only
entering, two-sided edges either way), ties going to the lower body index; no hit is body -1,
fraction 1.0, the ``RayHits`` convention. ``fctl.world2d.compiled`` computes the same numbers
with numba by walking the cells each ray crosses; this reference takes every group binned in
the cells of the ray's bounding box, a superset, and the least hit of both sets is the same
primitive with the same arithmetic, so the two agree bit for bit (tests/world2d).

Typical use::

    layer = Binned.of(shapes, cell, groups)    # or world2d.World2D, which keeps them
    t, body = first_hits(rays, [static_layer, robot_layer])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray
from fctl.world2d import grid as grids
from fctl.world2d.grid import Grid
from fctl.world2d.shapes import Shapes

# Rays per block of the reference: bounds its (ray, candidate) temporaries.
BLOCK = 4096


@dataclass(frozen=True)
class Binned:
    """Shapes and their grid: group g is edges ``[spans[g, 0], spans[g, 1])`` and circles
    ``[spans[g, 2], spans[g, 3])`` of ``shapes`` (one row a group: the compiled walk reads a
    group's four bounds from one cache line), all within the disc ``disc[g]`` of (cx, cy,
    r), r = inf for a group with no disc (the compiled walk skips a group a ray passes outside
    its disc; this reference tests them all, which finds the same least hit)."""

    shapes: Shapes
    grid: Grid
    spans: NDArray[np.int64]
    disc: FloatArray
    # Each group's member of a stacked group's world (-1: seen by every member: obstacles, and a
    # run's own robots).
    owner: NDArray[np.int64]
    # Rays the compiled cast takes together, against the groups binned in their joint box, each
    # ray culling them by their discs (1: each ray walks its own cells, as for obstacles, whose
    # groups have no disc). The least hit is the same either way.
    bundle: int = 1

    @cached_property
    def arrays(self) -> tuple[Any, ...]:
        """What ``fctl.world2d.compiled.first_hits`` takes of this layer, in its order (made
        once: a tick's cast would otherwise gather them anew for every height)."""
        g, s = self.grid, self.shapes
        return (g.member_shift, self.owner, self.disc, g.cell, g.mask, g.stride, g.start, g.items, self.spans, s.edges, s.edge_body, s.two_sided, s.circles, s.circle_body, self.bundle)


def each_primitive(shapes: Shapes, cell: float) -> Binned:
    """Every primitive its own group, edges binned along their length (static obstacles)."""
    e, c = shapes.edges, shapes.circles
    boxes = np.concatenate(
        [
            np.column_stack([np.minimum(e[:, 0], e[:, 2]), np.minimum(e[:, 1], e[:, 3]), np.maximum(e[:, 0], e[:, 2]), np.maximum(e[:, 1], e[:, 3])]),
            np.column_stack([c[:, 0] - c[:, 2], c[:, 1] - c[:, 2], c[:, 0] + c[:, 2], c[:, 1] + c[:, 2]]),
        ]
    ).reshape(-1, 4)
    segments = np.vstack([e, np.full((len(c), 4), np.nan)])
    grid = grids.build(boxes, cell, segments=segments)
    n_e, n_c = len(e), len(c)
    g = np.arange(n_e + n_c, dtype=np.int64)
    is_edge = g < n_e
    spans = np.column_stack([np.where(is_edge, g, 0), np.where(is_edge, g + 1, 0), np.where(is_edge, 0, g - n_e), np.where(is_edge, 0, g - n_e + 1)])
    no_disc = np.full((n_e + n_c, 3), np.inf)
    return Binned(shapes, grid, np.ascontiguousarray(spans, dtype=np.int64), no_disc, np.full(n_e + n_c, -1, dtype=np.int64))


def first_hits(rays: FloatArray, layers: Sequence[Binned]) -> tuple[FloatArray, NDArray[np.int64]]:
    """Fractions (R,) and bodies (R,) of the first hits of rays (R, 4) of (sx, sy, ex, ey)."""
    best_t = np.full(len(rays), np.inf)
    best_b = np.full(len(rays), -1, dtype=np.int64)
    for lo in range(0, len(rays), BLOCK):
        block = rays[lo : lo + BLOCK]
        for layer in layers:
            t, b = _layer_hits(block, layer)
            keep = best_t[lo : lo + BLOCK]
            kb = best_b[lo : lo + BLOCK]
            better = (t < keep) | ((t == keep) & (b < kb))
            keep[better] = t[better]
            kb[better] = b[better]
    best_t[best_b < 0] = 1.0
    return best_t, best_b


def _layer_hits(rays: FloatArray, layer: Binned) -> tuple[FloatArray, NDArray[np.int64]]:
    g = layer.grid
    n = len(rays)
    lo = np.floor(np.minimum(rays[:, :2], rays[:, 2:]) / g.cell).astype(np.int64)
    hi = np.floor(np.maximum(rays[:, :2], rays[:, 2:]) / g.cell).astype(np.int64)
    ray, ix, iy = _cells(lo, hi)
    b = grids.bucket(ix, iy, g.stride, g.mask)
    ray, entry = _expand(ray, g.start[b], g.start[b + 1])
    group = g.items[entry]
    t = np.full(n, np.inf)
    body = np.full(n, -1, dtype=np.int64)
    s = layer.shapes
    span = layer.spans[group]
    r_e, k_e = _expand(ray, span[:, 0], span[:, 1])
    if len(k_e):
        te = edge_fraction(rays[r_e], s.edges[k_e], s.two_sided[k_e])
        _least(t, body, r_e, te, s.edge_body[k_e])
    r_c, k_c = _expand(ray, span[:, 2], span[:, 3])
    if len(k_c):
        tc = circle_fraction(rays[r_c], s.circles[k_c])
        _least(t, body, r_c, tc, s.circle_body[k_c])
    return t, body


def _cells(lo: NDArray[np.int64], hi: NDArray[np.int64]) -> tuple[NDArray[np.int64], ...]:
    nx = hi[:, 0] - lo[:, 0] + 1
    counts = nx * (hi[:, 1] - lo[:, 1] + 1)
    ray = np.repeat(np.arange(len(lo), dtype=np.int64), counts)
    k = np.arange(len(ray), dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
    return ray, lo[ray, 0] + k % nx[ray], lo[ray, 1] + k // nx[ray]


def _expand(owner: NDArray[np.int64], lo: NDArray[np.int64], hi: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Every (owner, i) with lo <= i < hi, row by row."""
    counts = hi - lo
    rep = np.repeat(np.arange(len(owner)), counts)
    k = np.arange(len(rep), dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner[rep], lo[rep] + k


def _least(t: FloatArray, body: NDArray[np.int64], ray: NDArray[np.int64], tk: FloatArray, bk: NDArray[np.int64]) -> None:
    """Lower t[ray], body[ray] to each (tk, bk) that comes first (least t, then least body)."""
    hit = np.isfinite(tk)
    ray, tk, bk = ray[hit], tk[hit], bk[hit]
    order = np.lexsort((bk, tk, ray))
    first = np.ones(len(order), dtype=np.bool_)
    first[1:] = ray[order][1:] != ray[order][:-1]
    pick = order[first]
    r, tp, bp = ray[pick], tk[pick], bk[pick]
    better = (tp < t[r]) | ((tp == t[r]) & (bp < body[r]))
    t[r[better]] = tp[better]
    body[r[better]] = bp[better]


def edge_fraction(rays: FloatArray, edges: FloatArray, two_sided: NDArray[np.bool_]) -> FloatArray:
    """Where each ray meets its edge, as a fraction of the ray; inf for no hit. The same
    operations, in the same order, as ``fctl.world2d.compiled``'s."""
    sx, sy = rays[:, 0], rays[:, 1]
    dx, dy = rays[:, 2] - sx, rays[:, 3] - sy
    ax, ay = edges[:, 0], edges[:, 1]
    ex, ey = edges[:, 2] - ax, edges[:, 3] - ay
    denom = dx * ey - dy * ex
    qx, qy = ax - sx, ay - sy
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qx * ey - qy * ex) / denom
        u = (qx * dy - qy * dx) / denom
    facing = (denom < 0.0) | (two_sided & (denom != 0.0))
    ok = facing & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    return np.where(ok, t, np.inf)


def circle_fraction(rays: FloatArray, circles: FloatArray) -> FloatArray:
    """Where each ray enters its circle, as a fraction; inf for none (a start inside sees none)."""
    sx, sy = rays[:, 0], rays[:, 1]
    dx, dy = rays[:, 2] - sx, rays[:, 3] - sy
    fx, fy = sx - circles[:, 0], sy - circles[:, 1]
    r = circles[:, 2]
    a = dx * dx + dy * dy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    ok = (c > 0.0) & (disc >= 0.0) & (t >= 0.0) & (t <= 1.0)
    return np.where(ok, t, np.inf)
