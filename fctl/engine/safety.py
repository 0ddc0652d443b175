"""Collisions and clearances: footprint circles against each other and the world's obstacles.

Measured geometrically in the plane, identically in both dynamics modes: a robot is a circle of
its profile's radius; two robots collide when their centres are closer than two radii; a robot
hits an obstacle when its centre is closer than one radius to the obstacle's outline.

Pairs of robots are found with a uniform grid (cells of ``CELL`` metres), so large teams cost
O(N) per check instead of O(N^2); small teams use all pairs directly.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.geometry import FloatArray

CELL = 1.0  # m: every pair closer than this is found exactly
BRUTE_FORCE_BELOW = 256  # robots: below this, all pairs are cheaper than the grid


@functools.lru_cache(maxsize=8)
def all_pairs(n: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Every pair (i, j), i < j, of ``n`` robots, as two read-only index arrays."""
    # Built once per team size: np.triu_indices costs more than the distances of a small team.
    i, j = np.triu_indices(n, k=1)
    i.flags.writeable = False
    j.flags.writeable = False
    return i, j


def close_pairs(xy: FloatArray, cell: float) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray]:
    """All pairs (i < j) closer than ``cell``, with their distances."""
    n = len(xy)
    if n < 2:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    if n < BRUTE_FORCE_BELOW:
        i, j = all_pairs(n)
    else:
        c = np.floor(xy / cell).astype(np.int64)
        c -= c.min(axis=0)
        width = int(c[:, 1].max()) + 3
        key = c[:, 0] * width + c[:, 1]
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        parts_i, parts_j = [], []
        # Half of the 3x3 neighbourhood (plus the cell itself) finds each pair once.
        for dx, dy in ((0, 0), (0, 1), (1, -1), (1, 0), (1, 1)):
            want = key + dx * width + dy
            lo = np.searchsorted(sorted_key, want, side="left")
            hi = np.searchsorted(sorted_key, want, side="right")
            counts = hi - lo
            total = int(counts.sum())
            if total == 0:
                continue
            ii = np.repeat(np.arange(n), counts)
            starts = np.repeat(lo - np.cumsum(counts) + counts, counts)
            jj = order[starts + np.arange(total)]
            if (dx, dy) == (0, 0):
                keep = ii < jj
                ii, jj = ii[keep], jj[keep]
            parts_i.append(ii)
            parts_j.append(jj)
        if not parts_i:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty, np.zeros(0)
        i = np.concatenate(parts_i)
        j = np.concatenate(parts_j)
        lo_ij = np.minimum(i, j)
        j = np.maximum(i, j)
        i = lo_ij
    if fast.ON:
        tw: Any = fast.twins
        d = tw.pair_distances(xy, i, j)
    else:
        d = np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])
    if n < BRUTE_FORCE_BELOW:  # every pair is reported, near or not (i and j are read-only)
        return i, j, d
    keep = d < cell
    return i[keep], j[keep], d[keep]


def outside_bounds(xy: FloatArray, bounds: Any | None) -> NDArray[np.bool_]:
    """Which robots (rows of (N, 2) ``xy``) have their centre outside ``bounds``.

    ``bounds`` has ``xmin, xmax, ymin, ymax`` (``fctl.scenario.world.Bounds``) or is None (a world
    without bounds: nobody is ever outside). A centre on the boundary is inside.
    """
    if bounds is None:
        return np.zeros(len(xy), dtype=bool)
    x, y = xy[:, 0], xy[:, 1]
    return (x < bounds.xmin) | (x > bounds.xmax) | (y < bounds.ymin) | (y > bounds.ymax)


def out_of_bounds_events(
    t: float, xy: FloatArray, outside: NDArray[np.bool_], before: NDArray[np.bool_]
) -> list[dict[str, Any]]:
    """One ``out_of_bounds`` event per robot that is outside now and was inside before.

    Only the crossing is an event (like a collision's first contact): a robot that stays out
    for a minute is one event, not one per check.
    """
    return [
        {"t": t, "robot": int(k) + 1, "kind": "out_of_bounds", "x": float(xy[k, 0]), "y": float(xy[k, 1])}
        for k in np.flatnonzero(outside & ~before)
    ]


class SafetyMonitor:
    """Collisions, clearances and bounds; ``radius`` is every robot's, or one per robot."""

    def __init__(self, world: Any, radius: float | FloatArray, n: int) -> None:
        self.world = world
        self.bounds = getattr(world, "bounds", None)
        self.outside = np.zeros(n, dtype=bool)
        self.out_of_bounds = 0
        self.radius = radius
        self.n = n
        self.collisions = 0
        self.min_robot_distance = float("inf")
        self.min_obstacle_distance = float("inf")
        self.touching_obstacle = np.zeros(n, dtype=bool)
        self.touching_pairs: set[tuple[int, int]] = set()
        self.cell = max(CELL, 2.0 * float(np.max(radius)))
        # Axis-aligned boxes around every obstacle outline: a cheap lower bound on the distance
        # to it, so the exact (edges x robots) distance is computed only for robots that may be
        # the closest or touching.
        rings, circles = world.outlines()
        boxes = [(r[:, 0].min(), r[:, 1].min(), r[:, 0].max(), r[:, 1].max()) for r in rings]
        boxes += [(x - rr, y - rr, x + rr, y + rr) for x, y, rr in circles]
        self.aabb = np.array(boxes, dtype=float).reshape(-1, 4)

    def in_contact(self) -> NDArray[np.bool_]:
        """Which robots touched another robot or an obstacle at the last check."""
        touching = self.touching_obstacle.copy()
        for a, b in self.touching_pairs:
            touching[a] = touching[b] = True
        return touching

    def clearance_lower_bound(self, xy: FloatArray) -> FloatArray:
        """Distance from each point to the nearest obstacle's bounding box (inf without any)."""
        if len(self.aabb) == 0:
            return np.full(len(xy), np.inf)
        if fast.ON:
            tw: Any = fast.twins
            return tw.clearance_lower_bound(xy, self.aabb)  # type: ignore[no-any-return]
        # Per axis on (N, M) arrays, reusing buffers: this runs every check for every robot.
        x, y = xy[:, :1], xy[:, 1:2]
        gx = np.maximum(self.aabb[:, 0] - x, x - self.aabb[:, 2])
        np.maximum(gx, 0.0, out=gx)
        gy = np.maximum(self.aabb[:, 1] - y, y - self.aabb[:, 3])
        np.maximum(gy, 0.0, out=gy)
        gx *= gx
        gy *= gy
        gx += gy
        return np.sqrt(gx.min(axis=1))

    def check(self, t: float, poses: FloatArray, emit: Callable[[dict[str, Any]], None]) -> None:
        xy = poses[:, :2]
        if self.n > 1:
            i, j, dist = close_pairs(xy, self.cell)
            if len(dist):
                self.min_robot_distance = min(self.min_robot_distance, float(dist.min()))
            r = self.radius
            touch = dist < (r[i] + r[j] if isinstance(r, np.ndarray) else 2.0 * r)
            pairs = set(zip(i[touch].tolist(), j[touch].tolist(), strict=True)) if touch.any() else set()
            for a, b in sorted(pairs - self.touching_pairs):
                self.collisions += 1
                emit({"t": t, "robot": a + 1, "kind": "collision", "with": b + 1, "distance": float(np.hypot(*(xy[a] - xy[b])))})
            self.touching_pairs = pairs
        # Exact clearances only where they can change something: robots whose bound is below the
        # running minimum (they may lower it) or below zero (they may touch). Everyone else is
        # provably neither touching nor closer than a robot already seen.
        bound = self.clearance_lower_bound(xy) - self.radius
        exact = bound < max(self.min_obstacle_distance, 0.0)
        clearance = bound
        if exact.any():
            clearance = bound.copy()
            own = self.radius[exact] if isinstance(self.radius, np.ndarray) else self.radius
            clearance[exact] = self.world.signed_distance(xy[exact]) - own
            self.min_obstacle_distance = min(self.min_obstacle_distance, float(clearance[exact].min()))
        touching = clearance < 0.0
        for k in np.flatnonzero(touching & ~self.touching_obstacle) if touching.any() else ():
            self.collisions += 1
            emit({"t": t, "robot": int(k) + 1, "kind": "collision", "with": "obstacle", "distance": float(clearance[k])})
        self.touching_obstacle = touching
        if self.bounds is None:  # nobody is ever outside: self.outside stays all False
            return
        outside = outside_bounds(xy, self.bounds)
        for record in out_of_bounds_events(t, xy, outside, self.outside):
            self.out_of_bounds += 1
            emit(record)
        self.outside = outside
