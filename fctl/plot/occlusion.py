"""Rays and sensor fans cut by the world's obstacles, in the plane (pure numpy).

Figures and renders draw a sensor's footprint the way it sees: a ray stops at the first
obstacle outline it meets, and a field-of-view wedge is the region its rays reach. When a run
logged what its sensors sensed (``fctl.results.sensed_log``) the logged hits are drawn instead; this
module is the fallback from the world's geometry alone (other robots do not occlude here).

Typical use::

    d = cast(origins, angles, 1.5, world_geometry(run.scene))    # (M,) distances <= 1.5
    ring = visible_wedge((x, y), heading, fov, 3.0, geometry)    # (K, 2) polygon, apex first
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from fctl.results import WorldGeometry
from fctl.results.files import FloatArray

# Rays of a drawn wedge: 1.5 degree steps over a 240 degree fan, finer than a figure shows.
WEDGE_RAYS = 161


def outline_segments(geometry: WorldGeometry) -> FloatArray:
    """(S, 4) segments (x0, y0, x1, y1) of every polygon outline (rings close themselves)."""
    parts = []
    for ring in geometry.polygons:
        r = ring[:, :2]
        if len(r) < 2:
            continue
        if not np.allclose(r[0], r[-1]):
            r = np.vstack([r, r[:1]])
        parts.append(np.hstack([r[:-1], r[1:]]))
    return np.vstack(parts) if parts else np.zeros((0, 4))


def cast(
    origins: ArrayLike, angles: ArrayLike, max_range: float, geometry: WorldGeometry
) -> FloatArray:
    """Distance along each ray (origin (M, 2), angle (M,)) to the first obstacle outline,
    ``max_range`` when it meets none. A ray starting inside an obstacle stops at its exit."""
    o = np.asarray(origins, dtype=float).reshape(-1, 2)
    a = np.asarray(angles, dtype=float).reshape(-1)
    d = np.column_stack([np.cos(a), np.sin(a)])
    best = np.full(len(o), float(max_range))
    seg = outline_segments(geometry)
    if len(seg):
        p, q = seg[None, :, :2], seg[None, :, 2:]
        e = q - p  # (1, S, 2)
        w = p - o[:, None, :]  # (M, S, 2)
        den = d[:, None, 0] * e[..., 1] - d[:, None, 1] * e[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / den
            u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den
        hit = (np.abs(den) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
        t = np.where(hit, t, np.inf)
        best = np.minimum(best, t.min(axis=1))
    for cx, cy, r in geometry.circles:
        f = o - [cx, cy]
        b = (f * d).sum(axis=1)
        c = (f * f).sum(axis=1) - r * r
        disc = b * b - c
        ok = disc >= 0
        root = np.sqrt(np.where(ok, disc, 0.0))
        near, far = -b - root, -b + root
        t = np.where(near >= 0, near, far)
        best = np.where(ok & (t >= 0), np.minimum(best, t), best)
    return best


def visible_wedge(
    apex: Sequence[float],
    heading: float,
    fov: float,
    reach: float,
    geometry: WorldGeometry,
    rays: int = WEDGE_RAYS,
) -> FloatArray:
    """The part of a sensor wedge its rays reach: (rays + 1, 2) polygon, the apex first."""
    angles = heading + np.linspace(-fov / 2.0, fov / 2.0, max(rays, 2))
    origin = np.asarray(apex, dtype=float)[:2]
    dist = cast(np.repeat(origin[None], len(angles), axis=0), angles, reach, geometry)
    arc = origin + dist[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    return np.vstack([origin[None], arc])


def segment_crosses(geometry: WorldGeometry, start: ArrayLike, end: ArrayLike, margin: float = 1e-6) -> bool:
    """Whether the segment start-end passes into an obstacle further than ``margin`` from its
    end (a ray drawn through a wall). Used by tests and to check drawn overlays."""
    s = np.asarray(start, dtype=float)[:2]
    e = np.asarray(end, dtype=float)[:2]
    length = float(np.hypot(*(e - s)))
    if length <= margin:
        return False
    angle = float(np.arctan2(e[1] - s[1], e[0] - s[0]))
    return bool(cast(s[None], [angle], length, geometry)[0] < length - margin)
