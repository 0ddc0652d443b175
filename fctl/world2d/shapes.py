"""Planar primitives: straight edges and circles, each belonging to one body.

A ray meets an edge or a circle exactly (``fctl.world2d.cast``). Edges come in two kinds, the
way PyBullet's ray test sees the solid they bound:

- one-sided: the outline of a convex solid (a box, a robot's chassis), counter-clockwise. A ray
  hits it only entering the solid; a ray that starts inside a convex solid does not see it at
  all, as PyBullet's convex ray test reports nothing for a start inside the shape.
- two-sided: a face of a triangle mesh (the world's polygons, extruded as meshes by
  ``fctl.sim.build``), hit from either side, so a ray starting inside a polygon hits its wall.

Circles (cylinders, a sphere's section) are convex solids: hit only entering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray


@dataclass(frozen=True)
class Shapes:
    """Edges (E, 4) of (ax, ay, bx, by), circles (C, 3) of (cx, cy, r), and their bodies."""

    edges: FloatArray
    edge_body: NDArray[np.int64]
    two_sided: NDArray[np.bool_]
    circles: FloatArray
    circle_body: NDArray[np.int64]

    @property
    def count(self) -> int:
        """Primitives in all: edges first, then circles (``fctl.world2d.grid`` numbers them so)."""
        return len(self.edges) + len(self.circles)


def empty() -> Shapes:
    return Shapes(
        np.zeros((0, 4)), np.zeros(0, np.int64), np.zeros(0, np.bool_), np.zeros((0, 3)), np.zeros(0, np.int64)
    )


def ring_edges(ring: FloatArray) -> FloatArray:
    """The closing edges (K, 4) of a ring of K points, counter-clockwise whatever its winding."""
    pts = np.asarray(ring, dtype=float)
    x, y = pts[:, 0], pts[:, 1]
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0.0:
        pts = pts[::-1]
    return np.hstack([pts, np.roll(pts, -1, axis=0)])


def concat(parts: list[Shapes]) -> Shapes:
    if not parts:
        return empty()
    return Shapes(
        np.concatenate([s.edges for s in parts]).reshape(-1, 4),
        np.concatenate([s.edge_body for s in parts]).astype(np.int64),
        np.concatenate([s.two_sided for s in parts]).astype(np.bool_),
        np.concatenate([s.circles for s in parts]).reshape(-1, 3),
        np.concatenate([s.circle_body for s in parts]).astype(np.int64),
    )


def polygon(ring: FloatArray, body: int, two_sided: bool) -> Shapes:
    e = ring_edges(ring)
    return Shapes(
        e, np.full(len(e), body, np.int64), np.full(len(e), two_sided), np.zeros((0, 3)), np.zeros(0, np.int64)
    )


def circle(cx: float, cy: float, r: float, body: int) -> Shapes:
    return Shapes(
        np.zeros((0, 4)), np.zeros(0, np.int64), np.zeros(0, np.bool_), np.array([[cx, cy, r]]), np.array([body], np.int64)
    )
