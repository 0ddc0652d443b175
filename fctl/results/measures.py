"""The measures of a run, each computed in one place: formation position error, distances
between robots, clearance to obstacles.

Pure numpy over arrays of any shape (a tick, a run, rows): ``fctl.expect``, ``fctl.metrics``,
``fctl.reproduce`` and ``fctl.envs`` all call these, so "the error" and "the closest approach"
mean the same number in an expectation, results.csv, the report and a reward.

Typical use::

    err = position_error(run.d, run.beta, run.d0, run.beta0)   # (T, N) metres
    closest_pair(run.t, run.robots, run.x, run.y)              # (distance, a, b, time)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import body_frame_error

if TYPE_CHECKING:
    from fctl.scenario.world import World

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


def position_error(
    d: FloatArray, beta: FloatArray, d0: FloatArray, beta0: FloatArray
) -> FloatArray:
    """The formation position error, elementwise (m): |(d cos b, d sin b) - (d0 cos b0,
    d0 sin b0)|, the target's offset in the follower's frame from where it should be."""
    ex, ey = body_frame_error(d, beta, d0, beta0)
    return np.hypot(ex, ey)


def pair_distances(x: FloatArray, y: FloatArray) -> FloatArray:
    """Centre-to-centre distances (..., N, N) of robots at (..., N) positions; the diagonal
    (a robot and itself) is +inf, so a minimum is over distinct pairs."""
    dist = np.hypot(x[..., :, None] - x[..., None, :], y[..., :, None] - y[..., None, :])
    n = x.shape[-1]
    dist[..., np.arange(n), np.arange(n)] = np.inf
    return dist


def min_robot_distance(
    x: FloatArray, y: FloatArray, present: BoolArray, robots: IntArray, robot: int | None = None
) -> float | None:
    """The smallest distance between two robots over (T, N) positions, counting only robots
    with a row (``present``) at each tick; with ``robot``, only pairs that include that id.
    None when no tick has two robots (or the robot never has a neighbour)."""
    best = math.inf
    for k in range(x.shape[0]):
        here = present[k]
        if np.count_nonzero(here) < 2:
            continue
        xk, yk = x[k, here], y[k, here]
        if robot is not None:
            mine = np.flatnonzero(robots[here] == robot)
            if not len(mine):
                continue
            # The robot's row of the distances only: O(N) a tick.
            dist = np.hypot(xk[mine, None] - xk[None, :], yk[mine, None] - yk[None, :])
            dist[np.arange(len(mine)), mine] = np.inf
            best = min(best, float(dist.min()))
        else:
            best = min(best, closest_distance(xk, yk))
    return None if math.isinf(best) else best


def closest_distance(x: FloatArray, y: FloatArray) -> float:
    """The smallest centre-to-centre distance of robots at (N,) positions, N >= 2.

    A small team takes all pairs; from ``GRID_FROM`` robots, memory and time are O(N) for a team
    whose robots keep apart: the closest of the robots sorted by (x, y) is an upper bound ``u`` of
    the answer, and every pair closer than ``u`` is among the grid's neighbours in cells of ``u``
    (``fctl.sensing.grid``), where the same hypot gives the same number as all pairs."""
    from fctl.sensing.grid import GRID_FROM, adjacent_pairs

    if len(x) < GRID_FROM:
        return float(pair_distances(x, y).min())
    order = np.lexsort((y, x))
    u = float(np.hypot(np.diff(x[order]), np.diff(y[order])).min())
    if u == 0.0:
        return 0.0
    i, j = adjacent_pairs(np.stack([x, y], axis=1), u * (1.0 + 1e-9) + 1e-12)
    return min(u, float(np.hypot(x[i] - x[j], y[i] - y[j]).min())) if len(i) else u


def closest_pair(
    t: FloatArray, robots: IntArray, x: FloatArray, y: FloatArray
) -> tuple[float, int, int, float]:
    """(distance, robot a, robot b, time) of the closest approach of two robot centres."""
    dist = pair_distances(x, y)  # (T, N, N)
    k, a, b = np.unravel_index(int(np.argmin(dist)), dist.shape)
    return float(dist[k, a, b]), int(robots[a]), int(robots[b]), float(t[k])


def obstacle_clearance(
    world: World, x: FloatArray, y: FloatArray, radius: float | FloatArray
) -> FloatArray:
    """Distance (m) from each robot's edge to the nearest obstacle, the shape of ``x`` (T, N);
    negative inside one. ``radius`` is the team's or each robot's (N,)."""
    xy = np.stack([x.ravel(), y.ravel()], axis=1)
    return np.asarray(world.signed_distance(xy)).reshape(x.shape) - radius


def closest_obstacle(
    world: World,
    t: FloatArray,
    robots: IntArray,
    x: FloatArray,
    y: FloatArray,
    radius: float | FloatArray,
) -> tuple[float, int, float] | None:
    """(clearance, robot, time) of the closest approach of a robot's edge to an obstacle;
    None in a world without obstacles."""
    if world.obstacle_count == 0:
        return None
    clearance = obstacle_clearance(world, x, y, radius)
    k, i = np.unravel_index(int(np.argmin(clearance)), clearance.shape)
    return float(clearance[k, i]), int(robots[i]), float(t[k])
