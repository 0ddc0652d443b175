"""Collisions and clearances: footprint circles against each other and the world's obstacles.

Measured geometrically in the plane, identically in both dynamics modes: a robot is a circle of
its profile's radius; two robots collide when their centres are closer than two radii; a robot
hits an obstacle when its centre is closer than one radius to the obstacle's outline.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from fctl.geometry import FloatArray


class SafetyMonitor:
    def __init__(self, world: Any, radius: float, n: int) -> None:
        self.world = world
        self.radius = radius
        self.n = n
        self.collisions = 0
        self.min_robot_distance = float("inf")
        self.min_obstacle_distance = float("inf")
        self.touching_obstacle = np.zeros(n, dtype=bool)
        self.touching_pairs: set[tuple[int, int]] = set()
        self.iu = np.triu_indices(n, k=1)

    def check(self, t: float, poses: FloatArray, emit: Callable[[dict[str, Any]], None]) -> None:
        xy = poses[:, :2]
        if self.n > 1:
            diff = xy[:, None, :] - xy[None, :, :]
            dist = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))[self.iu]
            self.min_robot_distance = min(self.min_robot_distance, float(dist.min()))
            close = np.flatnonzero(dist < 2.0 * self.radius)
            pairs = {(int(self.iu[0][c]), int(self.iu[1][c])) for c in close}
            for i, j in sorted(pairs - self.touching_pairs):
                self.collisions += 1
                emit({"t": t, "robot": i + 1, "kind": "collision", "with": j + 1, "distance": float(np.hypot(*(xy[i] - xy[j])))})
            self.touching_pairs = pairs
        clearance = self.world.signed_distance(xy) - self.radius
        if np.isfinite(clearance).any():
            self.min_obstacle_distance = min(self.min_obstacle_distance, float(clearance.min()))
        touching = clearance < 0.0
        for i in np.flatnonzero(touching & ~self.touching_obstacle):
            self.collisions += 1
            emit({"t": t, "robot": int(i) + 1, "kind": "collision", "with": "obstacle", "distance": float(clearance[i])})
        self.touching_obstacle = touching
