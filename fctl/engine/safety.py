"""Collisions and clearances: footprint circles against each other and the world's obstacles.

Measured geometrically in the plane, identically in both dynamics modes: a robot is a circle of
its profile's radius; two robots collide when their centres are closer than two radii; a robot
hits an obstacle when its centre is closer than one radius to the obstacle's outline.

Pairs of robots are found with a uniform grid (cells of ``CELL`` metres, ``fctl.sensing.grid``), so large teams cost
O(N) per check instead of O(N^2); small teams use all pairs directly.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.geometry import FloatArray
from fctl.sensing.grid import GRID_FROM, adjacent_pairs

CELL = 1.0  # m: every pair closer than this is found exactly
BRUTE_FORCE_BELOW = GRID_FROM  # robots: below this, all pairs are cheaper than the grid

Emit = Callable[[dict[str, Any]], None]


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
        i, j = adjacent_pairs(xy, cell)
    d = pair_distances(xy, i, j)
    if n < BRUTE_FORCE_BELOW:  # every pair is reported, near or not (i and j are read-only)
        return i, j, d
    keep = d < cell
    return i[keep], j[keep], d[keep]


def pair_distances(xy: FloatArray, i: NDArray[np.int64], j: NDArray[np.int64]) -> FloatArray:
    """The distance of every pair (i[k], j[k]) of rows of ``xy``."""
    if fast.ON:
        tw: Any = fast.twins
        return tw.pair_distances(xy, i, j)  # type: ignore[no-any-return]
    return np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])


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

    def check(self, t: float, poses: FloatArray, emit: Emit) -> None:
        """Check ``poses`` (N, 3) for this monitor's team alone, with no stop policy."""
        check_members([_Watched(self, emit)], t, poses[:, :2])


class Checked(Protocol):
    """What ``check_members`` reads and updates of a run: its monitor, its event sink and its
    stop policy (``TickKernel``)."""

    safety: SafetyMonitor
    stop_on_contact: bool
    stopped: NDArray[np.bool_]

    @property
    def emit(self) -> Emit: ...


@dataclass
class _Watched:
    """A team watched without a stop policy (``SafetyMonitor.check``)."""

    safety: SafetyMonitor
    emit: Emit
    stop_on_contact: bool = False
    stopped: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))


def _now(m: int, fn: Callable[..., None], *args: Any) -> None:
    fn(*args)


def check_members(
    runs: Sequence[Checked],
    t: float,
    xy: FloatArray,
    call: Callable[..., None] = _now,
    dead: Collection[int] = (),
) -> None:
    """The safety check of M runs of one world at once, M = 1 for a run alone.

    ``xy`` stacks every run's robot centres in order (run m's rows m*N..(m+1)*N). Distances,
    bounds and clearances are computed once over all robots; each run keeps its own running
    minima, contacts and events, and its ``collisions stop`` policy (a robot found in contact is
    stopped from this tick). Run m's reporting goes through ``call(m, fn, *args)`` (a group
    drops a run whose report raised); runs in ``dead`` are left alone.
    """
    count = len(runs)
    mons = [r.safety for r in runs]
    n = mons[0].n
    radius = mons[0].radius if count == 1 else _stacked_radius(mons)
    if n > 1:
        if n < BRUTE_FORCE_BELOW:
            i, j = _stacked_pairs(n, count)
            dist = pair_distances(xy, i, j)
            touch = dist < (radius[i] + radius[j] if isinstance(radius, np.ndarray) else 2.0 * radius)
            per = len(i) // count
            lowest = [dist.min()] if count == 1 else dist.reshape(count, per).min(axis=1)
            touching_any = _by_run(touch, count)
            for m, mon in enumerate(mons):
                if m in dead:
                    continue
                mon.min_robot_distance = min(mon.min_robot_distance, float(lowest[m]))
                if touching_any[m] or mon.touching_pairs:
                    call(m, _robot_contacts, mon, t, xy[m * n : (m + 1) * n], touch[m * per : (m + 1) * per], runs[m].emit)
        else:
            for m, mon in enumerate(mons):
                if m not in dead:
                    call(m, _gridded_contacts, mon, t, xy[m * n : (m + 1) * n], runs[m].emit)
    # Exact clearances only where they can change something: robots whose bound is below their
    # run's running minimum (they may lower it) or below zero (they may touch). Everyone else is
    # provably neither touching nor closer than a robot already seen.
    bound = mons[0].clearance_lower_bound(xy) - radius
    floor: Any = max(mons[0].min_obstacle_distance, 0.0)
    if count > 1:
        floor = np.repeat([max(mon.min_obstacle_distance, 0.0) for mon in mons], n)
    exact = bound < floor
    clearance = bound
    if exact.any():
        clearance = bound.copy()
        own = radius[exact] if isinstance(radius, np.ndarray) else radius
        clearance[exact] = mons[0].world.signed_distance(xy[exact]) - own
        closer = _by_run(exact, count)
    else:
        closer = [False] * count
    touching = clearance < 0.0
    outside = outside_bounds(xy, mons[0].bounds)
    # Which runs have anything to report (a new contact, a robot leaving the bounds, a robot in
    # contact that is not stopped yet): only those go through the per-run code.
    news = touching & ~_cat([mon.touching_obstacle for mon in mons])
    news |= outside & ~_cat([mon.outside for mon in mons])
    if any(r.stop_on_contact for r in runs):
        in_pair = np.zeros(n * count, dtype=bool)  # robots of a touching pair (in_contact's half)
        for m, mon in enumerate(mons):
            for a, b in mon.touching_pairs:
                in_pair[m * n + a] = in_pair[m * n + b] = True
        news |= (touching | in_pair) & ~_cat([r.stopped for r in runs])
    hot = _by_run(news, count)
    for m, mon in enumerate(mons):
        if m in dead:
            continue
        sl = slice(m * n, (m + 1) * n)
        if closer[m]:
            mon.min_obstacle_distance = min(mon.min_obstacle_distance, float(clearance[sl][exact[sl]].min()))
        if hot[m]:
            call(m, _obstacle_contacts, runs[m], t, xy[sl], clearance[sl], touching[sl], outside[sl])
        else:
            mon.touching_obstacle, mon.outside = touching[sl], outside[sl]


def _by_run(flags: NDArray[np.bool_], count: int) -> Any:
    """Whether each run has any of ``flags`` (its robots' rows), indexable by run."""
    if count == 1:
        return [flags.any()]
    return flags.reshape(count, -1).any(axis=1)


def _cat(arrays: Sequence[np.ndarray]) -> np.ndarray:
    return arrays[0] if len(arrays) == 1 else np.concatenate(arrays)


def _stacked_radius(mons: Sequence[SafetyMonitor]) -> float | FloatArray:
    """Every robot's radius: one number when the runs share one, else one per stacked robot."""
    radii = [mon.radius for mon in mons]
    if all(not isinstance(r, np.ndarray) for r in radii) and len(set(radii)) == 1:  # type: ignore[arg-type]
        return radii[0]
    return _cat([np.broadcast_to(np.asarray(r, dtype=float), (mon.n,)) for r, mon in zip(radii, mons, strict=True)])


@functools.lru_cache(maxsize=8)
def _stacked_pairs(n: int, count: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """``all_pairs(n)`` of each of ``count`` runs, in the rows of the stacked robots."""
    i, j = all_pairs(n)
    if count == 1:
        return i, j
    shift = np.repeat(np.arange(count) * n, len(i))
    si, sj = np.tile(i, count) + shift, np.tile(j, count) + shift
    si.flags.writeable = False
    sj.flags.writeable = False
    return si, sj


def _robot_contacts(mon: SafetyMonitor, t: float, xy: FloatArray, touch: NDArray[np.bool_], emit: Emit) -> None:
    """One run's robot-pair contacts, given which of its pairs (``all_pairs``) touch."""
    i, j = all_pairs(len(xy))
    pairs = set(zip(i[touch].tolist(), j[touch].tolist(), strict=True))
    _report_pairs(mon, t, xy, pairs, emit)


def _gridded_contacts(mon: SafetyMonitor, t: float, xy: FloatArray, emit: Emit) -> None:
    """One large team's robot pairs, found through the grid (``close_pairs``)."""
    i, j, dist = close_pairs(xy, mon.cell)
    if len(dist):
        mon.min_robot_distance = min(mon.min_robot_distance, float(dist.min()))
    r = mon.radius
    touch = dist < (r[i] + r[j] if isinstance(r, np.ndarray) else 2.0 * r)
    pairs = set(zip(i[touch].tolist(), j[touch].tolist(), strict=True)) if touch.any() else set()
    _report_pairs(mon, t, xy, pairs, emit)


def _report_pairs(mon: SafetyMonitor, t: float, xy: FloatArray, pairs: set[tuple[int, int]], emit: Emit) -> None:
    for a, b in sorted(pairs - mon.touching_pairs):
        mon.collisions += 1
        emit({"t": t, "robot": a + 1, "kind": "collision", "with": b + 1, "distance": float(np.hypot(*(xy[a] - xy[b])))})
    mon.touching_pairs = pairs


def _obstacle_contacts(
    run: Checked, t: float, xy: FloatArray, clearance: FloatArray, touching: NDArray[np.bool_], outside: NDArray[np.bool_]
) -> None:
    """One run's obstacle contacts and bound crossings, then its stop policy."""
    mon, emit = run.safety, run.emit
    for k in np.flatnonzero(touching & ~mon.touching_obstacle):
        mon.collisions += 1
        emit({"t": t, "robot": int(k) + 1, "kind": "collision", "with": "obstacle", "distance": float(clearance[k])})
    mon.touching_obstacle = touching
    if (outside & ~mon.outside).any():
        for record in out_of_bounds_events(t, xy, outside, mon.outside):
            mon.out_of_bounds += 1
            emit(record)
    mon.outside = outside
    if run.stop_on_contact:
        new = mon.in_contact() & ~run.stopped
        for i in np.flatnonzero(new):
            emit({"t": t, "robot": int(i) + 1, "kind": "stopped", "reason": "collision"})
        run.stopped = run.stopped | new
