"""Collisions and clearances: footprint circles against each other and the world's obstacles.

Measured geometrically in the plane, identically in both dynamics modes: a robot is a circle of
its profile's radius; two robots collide when their centres are closer than two radii; a robot
hits an obstacle when its centre is closer than one radius to the obstacle's outline.

Pairs of robots are found with a uniform grid (cells of ``CELL`` metres, ``fctl.sensing.grid``; on
the twins' path one compiled pass, ``numba_twins.grid_contacts``), so large teams cost O(N) per check
instead of O(N^2); small teams use all pairs directly.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.fast import layout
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
    # One difference of the rows, then its two columns: the same subtractions as indexing each
    # column of each row apart, in fewer numpy calls.
    diff = xy[i] - xy[j]
    return np.hypot(diff[:, 0], diff[:, 1])


def outside_bounds(xy: FloatArray, bounds: Any | None) -> NDArray[np.bool_]:
    """Which robots (rows of (N, 2) ``xy``) have their centre outside ``bounds``.

    ``bounds`` has ``xmin, xmax, ymin, ymax`` (``fctl.scenario.world.Bounds``) or is None (a world
    without bounds: nobody is ever outside). A centre on the boundary is inside.
    """
    if bounds is None:
        return np.zeros(len(xy), dtype=bool)
    if fast.ON:
        tw: Any = fast.twins
        return tw.outside_bounds(xy, float(bounds.xmin), float(bounds.xmax), float(bounds.ymin), float(bounds.ymax))  # type: ignore[no-any-return]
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
    """Collisions, clearances and bounds; ``radius`` is every robot's, or one per robot.

    The running state a quiet check updates (the minima, who touches an obstacle, who is
    outside the bounds, who is in a touching pair) lives in a ``SafetyStack``'s arrays: the
    monitor's own stack of one, or the stack of the runs it is checked with
    (``check_members``). Read it through the attributes as ever; the arrays
    ``touching_obstacle`` and ``outside`` are views that the next check overwrites.
    """

    stack: SafetyStack  # the stack its state lives in (bind)
    row: int  # this monitor's run in its stack
    _touching: NDArray[np.bool_]  # views of its rows of the stack's arrays
    _outside: NDArray[np.bool_]
    paired: NDArray[np.bool_]  # (N,) in a touching pair at the last check (a view, as the two above)
    # The bytes of the last check's touch flags of all pairs (a small team's), for which
    # touching_pairs stands; None when they were set otherwise. The same flags again report
    # nothing and change nothing: a check compares bytes instead of building the pairs.
    touch_key: bytes | None
    # (stopped, touch_key) of a run alone when every robot of its pairs was found stopped: the
    # same pairs and the same ``stopped`` array (replaced, never written in place) again need
    # no test (``_held_news``).
    settled: tuple[NDArray[np.bool_], bytes] | None = None

    def __init__(self, world: Any, radius: float | FloatArray, n: int) -> None:
        self.world = world
        self.bounds = getattr(world, "bounds", None)
        self.out_of_bounds = 0
        self.radius = radius
        self.radii = _each(radius, n)  # every robot's radius, one each (the compiled grid's)
        self.n = n
        self.collisions = 0
        self._pairs: set[tuple[int, int]] = set()
        self.touch_key = bytes(n * (n - 1) // 2) if 1 < n < BRUTE_FORCE_BELOW else None  # no pair touches
        self.cell = max(CELL, 2.0 * float(np.max(radius)))
        # Axis-aligned boxes around every obstacle outline: a cheap lower bound on the distance
        # to it, so the exact (edges x robots) distance is computed only for robots that may be
        # the closest or touching.
        rings, circles = world.outlines()
        boxes = [(r[:, 0].min(), r[:, 1].min(), r[:, 0].max(), r[:, 1].max()) for r in rings]
        boxes += [(x - rr, y - rr, x + rr, y + rr) for x, y, rr in circles]
        self.aabb = np.array(boxes, dtype=float).reshape(-1, 4)
        self._low, self._high = self.aabb[None, :, :2].copy(), self.aabb[None, :, 2:].copy()  # (1, M, 2) corners
        SafetyStack([self], _StackState.fresh(1, n))

    def bind(self, stack: SafetyStack, row: int) -> None:
        """Keep this monitor's running state in row ``row`` of ``stack``'s arrays."""
        state, rows = stack.state, slice(row * self.n, (row + 1) * self.n)
        self.stack, self.row = stack, row
        self._touching, self._outside, self.paired = state.touching[rows], state.outside[rows], state.paired[rows]

    @property
    def min_robot_distance(self) -> float:
        return float(self.stack.state.min_robot[self.row])

    @min_robot_distance.setter
    def min_robot_distance(self, value: float) -> None:
        self.stack.state.min_robot[self.row] = value
        self.stack.minima_changed()

    @property
    def min_obstacle_distance(self) -> float:
        return float(self.stack.state.min_obstacle[self.row])

    @min_obstacle_distance.setter
    def min_obstacle_distance(self, value: float) -> None:
        self.stack.state.min_obstacle[self.row] = value
        self.stack.minima_changed()

    @property
    def touching_obstacle(self) -> NDArray[np.bool_]:
        """(N,) which robots touched an obstacle at the last check."""
        return self._touching

    @touching_obstacle.setter
    def touching_obstacle(self, value: NDArray[np.bool_]) -> None:
        self._touching[...] = value

    @property
    def outside(self) -> NDArray[np.bool_]:
        """(N,) which robots were outside the bounds at the last check."""
        return self._outside

    @outside.setter
    def outside(self, value: NDArray[np.bool_]) -> None:
        self._outside[...] = value

    @property
    def touching_pairs(self) -> set[tuple[int, int]]:
        """The robot pairs (a < b, 0-based) in contact at the last check."""
        return self._pairs

    @touching_pairs.setter
    def touching_pairs(self, pairs: set[tuple[int, int]]) -> None:
        self._pairs = pairs
        self.touch_key = None
        self.paired[...] = False
        if pairs:
            self.paired[[k for pair in pairs for k in pair]] = True

    def in_contact(self) -> NDArray[np.bool_]:
        """Which robots touched another robot or an obstacle at the last check."""
        return self._touching | self.paired

    def clearance_lower_bound(self, xy: FloatArray) -> FloatArray:
        """Distance from each point to the nearest obstacle's bounding box (inf without any)."""
        if len(self.aabb) == 0:
            return np.full(len(xy), np.inf)
        if fast.ON:
            tw: Any = fast.twins
            return tw.clearance_lower_bound(xy, self.aabb)  # type: ignore[no-any-return]
        # Both axes at once on an (N, M, 2) array, reusing it: this runs every check for every
        # robot, and a small team's check is the number of numpy calls.
        p = xy[:, None, :]
        gap = np.maximum(self._low - p, p - self._high)
        np.maximum(gap, 0.0, out=gap)
        gap *= gap
        return np.sqrt((gap[:, :, 0] + gap[:, :, 1]).min(axis=1))

    def check(self, t: float, poses: FloatArray, emit: Emit) -> None:
        """Check ``poses`` (N, 3) for this monitor's team alone, with no stop policy."""
        check_members([_Watched(self, emit)], t, poses[:, :2])


@dataclass(eq=False)
class _StackState:
    """The running state of M monitors of N robots, stacked (run m's robots m*N..(m+1)*N)."""

    min_robot: FloatArray  # (M,)
    min_obstacle: FloatArray  # (M,)
    touching: NDArray[np.bool_]  # (M*N,) touching an obstacle at the last check
    outside: NDArray[np.bool_]  # (M*N,) outside the bounds at the last check
    paired: NDArray[np.bool_]  # (M*N,) in a touching pair at the last check

    @classmethod
    def fresh(cls, count: int, n: int) -> _StackState:
        robots = count * n
        return cls(np.full(count, np.inf), np.full(count, np.inf), *(np.zeros(robots, dtype=bool) for _ in range(3)))

    @classmethod
    def of(cls, mons: Sequence[SafetyMonitor]) -> _StackState:
        """The monitors' state so far, copied into one set of stacked arrays."""
        return cls(
            np.array([mon.min_robot_distance for mon in mons], dtype=float),
            np.array([mon.min_obstacle_distance for mon in mons], dtype=float),
            np.concatenate([mon.touching_obstacle for mon in mons]),
            np.concatenate([mon.outside for mon in mons]),
            np.concatenate([mon.paired for mon in mons]),
        )


class SafetyStack:
    """M monitors of one world and team size checked together (``check_members``): their running
    state in one set of stacked arrays that each monitor views, and what every check of them
    shares (each stacked robot's radius, the pairs to measure, the runs' stop flags stacked),
    computed once.

    A stack of M > 1 serves one list of runs (``of`` compares them by identity, which reads
    nothing of a run). A monitor lives in one stack at a time: joining another one
    leaves this one stale, never used again for a check.
    """

    def __init__(self, mons: Sequence[SafetyMonitor], state: _StackState, runs: Sequence[Checked] = ()) -> None:
        self.mons = list(mons)
        self.count, self.n = len(mons), mons[0].n
        self.state = state
        self.stale = False
        # Nobody is outside a world without bounds, nobody touches an obstacle on most checks:
        # one read-only row of False for every check.
        self.nobody = np.zeros(self.count * self.n, dtype=bool)
        self.nobody.flags.writeable = False
        # floors()' two halves, each while its minima stand: a check that lowers one of them
        # (most checks near an obstacle lower the closest obstacle distance) leaves the other.
        self._robot_floor: FloatArray | None = None
        self._obstacle_floor: FloatArray | None = None
        # M > 1: the runs served and, where some stops on contact, their ``stopped`` stacked (a
        # new array whenever one changes, so that a caller may keep it).
        self.runs = list(runs)
        self.stopped = np.concatenate([r.stopped for r in runs]) if any(r.stop_on_contact for r in runs) else None
        first = mons[0]
        self.world, self.bounds = first.world, first.bounds
        self.radius = first.radius if self.count == 1 else _stacked_radius(self.mons)
        self.pairs: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None
        self.reach: float | FloatArray = 2.0 * self.radius
        if 1 < self.n < BRUTE_FORCE_BELOW:
            i, j = self.pairs = _stacked_pairs(self.n, self.count)
            if isinstance(self.radius, np.ndarray):
                self.reach = self.radius[i] + self.radius[j]
        # The twins take every per-pair and per-robot value as an array (fctl.fast.numba_twins).
        # (A large team has no pairs here, whatever its radii: _gridded_contacts finds them.)
        self.each_reach = np.zeros(0) if self.pairs is None else _each(self.reach, len(self.pairs[0]))
        self.each_radius = _each(self.radius, self.count * self.n)
        # _clearances' one compiled call (a run alone in a world of polygons): the edges it measures.
        self.edges = first.world.polygon_edges() if self.count == 1 and len(first.aabb) else None
        # _check_one's quiet test (a run alone, a small team): the key of no pair touching, the
        # bounds' limits (empty: none) and the outlines it measures (none: no obstacle, or a
        # cylinder among them, which only the full check measures).
        self.quiet: tuple[bytes, FloatArray, tuple[FloatArray, FloatArray, NDArray[np.int64]]] | None = None
        if self.count == 1 and self.pairs is not None:
            b = self.bounds
            limits = np.zeros(0) if b is None else np.array([b.xmin, b.xmax, b.ymin, b.ymax], dtype=float)
            self.quiet = (bytes(len(self.pairs[0])), limits, self.edges or _NO_EDGES)
        for row, mon in enumerate(self.mons):
            old: SafetyStack | None = getattr(mon, "stack", None)  # None: a monitor being made
            if old is not None:
                old.stale = True
            mon.bind(self, row)

    @classmethod
    def of(cls, runs: Sequence[Checked]) -> SafetyStack:
        """The stack of exactly these runs' monitors, in this order: the one they live in (a run
        keeps its monitor for life), else a new one with their state so far."""
        if len(runs) == 1:
            mon = runs[0].safety
            if mon.stack.count == 1 and not mon.stack.stale:
                return mon.stack
            return cls([mon], _StackState.of([mon]))
        stack = runs[0].safety.stack
        if stack.stale or len(stack.runs) != len(runs) or not all(map(operator.is_, stack.runs, runs)):
            mons = list(map(_SAFETY, runs))
            stack = cls(mons, _StackState.of(mons), runs)
        return stack

    def floors(self) -> tuple[FloatArray, FloatArray]:
        """Per stacked pair, its run's closest robot distance so far; per stacked robot, its run's
        closest obstacle distance so far, at least 0 (below them something may change)."""
        state = self.state
        if self._robot_floor is None:
            per = 0 if self.pairs is None else len(self.pairs[0]) // self.count
            self._robot_floor = np.repeat(state.min_robot, per)
        if self._obstacle_floor is None:
            self._obstacle_floor = np.repeat(np.maximum(state.min_obstacle, 0.0), self.n)
        return self._robot_floor, self._obstacle_floor

    def minima_changed(self, robot: bool = True, obstacle: bool = True) -> None:
        """The runs' closest robot (``robot``) or obstacle (``obstacle``) distances may have
        changed: their floors are computed again when next asked for."""
        if robot:
            self._robot_floor = None
        if obstacle:
            self._obstacle_floor = None

    def stop(self, row: int, stopped: NDArray[np.bool_]) -> None:
        """Run ``row``'s robots ``stopped`` are now stopped (its ``stopped`` was replaced)."""
        if self.stopped is not None:
            self.stopped = self.stopped.copy()
            self.stopped[row * self.n : (row + 1) * self.n] = stopped

    def alive(self, dead: Collection[int]) -> NDArray[np.bool_] | None:
        """(M,) which runs are not in ``dead``; None when none is."""
        if not dead:
            return None
        alive = np.ones(self.count, dtype=bool)
        alive[[m for m in dead if m < self.count]] = False
        return alive


class Checked(Protocol):
    """What ``check_members`` reads and updates of a run: its monitor (the same for the run's
    life), its event sink and its stop policy (``TickKernel``). Its ``stopped`` is replaced by
    ``check_members`` alone, never written in place."""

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


_SAFETY = operator.attrgetter("safety")
# quiet_check's outlines where there are none to measure (no obstacle, or a cylinder among them).
_NO_EDGES = (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=np.int64))


def check_members(
    runs: Sequence[Checked],
    t: float,
    xy: FloatArray,
    call: Callable[..., None] = _now,
    dead: Collection[int] = (),
) -> NDArray[np.bool_] | None:
    """The safety check of M runs of one world at once, M = 1 for a run alone; the runs'
    ``stopped`` stacked after it (M*N,), or None where no run stops on contact.

    ``xy`` stacks every run's robot centres in order (run m's rows m*N..(m+1)*N). Distances,
    bounds, clearances and the running minima are computed once over all robots (the runs'
    ``SafetyStack``); only a run with something to report goes through its own code: its
    contacts, events and its ``collisions stop`` policy (a robot found in contact is stopped
    from this tick). Run m's reporting goes through ``call(m, fn, *args)`` (a group drops a run
    whose report raised); runs in ``dead`` are left alone. The stacked ``stopped`` is a new
    array whenever a run's changed (a caller may keep it) and the same one otherwise.
    """
    stack = SafetyStack.of(runs)
    if stack.count == 1 and not dead:
        return _check_one(stack, runs[0], t, xy, call)
    if stack.n > 1:
        if stack.pairs is not None:
            _robot_phase(stack, runs, t, xy, call, dead)
        else:
            n = stack.n
            for m, mon in enumerate(stack.mons):
                if m not in dead:
                    call(m, _gridded_contacts, mon, t, xy[m * n : (m + 1) * n], runs[m].emit)
    _obstacle_phase(stack, runs, t, xy, call, dead)
    if stack.count == 1:
        return runs[0].stopped if runs[0].stop_on_contact else None
    return stack.stopped


def _robot_phase(stack: SafetyStack, runs: Sequence[Checked], t: float, xy: FloatArray, call: Callable[..., None], dead: Collection[int]) -> None:
    """Every run's robot pairs (all pairs of a small team): the minima over all runs at once, then
    the contacts of the runs with a pair touching now or before."""
    assert stack.pairs is not None
    count, n, state = stack.count, stack.n, stack.state
    dist, touch, below = pair_contacts(stack, xy)
    per = len(touch) // count
    if below:
        _robot_minima(stack, dist, stack.alive(dead))
    hot = []
    if _any(touch) or _any(state.paired):
        hot = np.flatnonzero(touch.reshape(count, per).any(axis=1) | state.paired.reshape(count, n).any(axis=1)).tolist()
    for m in hot:
        own = touch[m * per : (m + 1) * per]
        if m not in dead and own.tobytes() != stack.mons[m].touch_key:  # else the same pairs as before
            call(m, _robot_contacts, stack.mons[m], t, xy[m * n : (m + 1) * n], own, runs[m].emit)


def pair_contacts(stack: SafetyStack, xy: FloatArray) -> tuple[FloatArray, NDArray[np.bool_], bool]:
    """The distance of each of ``stack``'s pairs (a small team's, stacked), which of them
    touch, and whether any is below its run's closest distance so far (``floors``; else no
    run's minimum changes)."""
    assert stack.pairs is not None
    i, j = stack.pairs
    if fast.ON:
        tw: Any = fast.twins
        return tw.pair_contacts(xy, i, j, stack.each_reach, stack.floors()[0])  # type: ignore[no-any-return]
    dist = pair_distances(xy, i, j)
    return dist, dist < stack.reach, _any(dist < stack.floors()[0])


def obstacle_bounds(stack: SafetyStack, xy: FloatArray) -> tuple[FloatArray, bool]:
    """A lower bound on each stacked robot's clearance (``clearance_lower_bound`` less its
    radius) and whether any is below its run's floor (``floors``: it may touch or lower the
    minimum)."""
    mon = stack.mons[0]
    if fast.ON and len(mon.aabb):
        tw: Any = fast.twins
        return tw.obstacle_bounds(xy, mon.aabb, stack.each_radius, stack.floors()[1])  # type: ignore[no-any-return]
    bound = mon.clearance_lower_bound(xy)
    bound -= stack.radius
    return bound, _any(bound < stack.floors()[1])


def _robot_minima(stack: SafetyStack, dist: FloatArray, alive: NDArray[np.bool_] | None) -> None:
    """Lower the runs' closest robot distances to this check's (``dist`` of the stacked pairs)."""
    _lower(stack.state.min_robot, dist.reshape(stack.count, -1).min(axis=1), alive)
    stack.minima_changed(obstacle=False)


def _obstacle_phase(stack: SafetyStack, runs: Sequence[Checked], t: float, xy: FloatArray, call: Callable[..., None], dead: Collection[int]) -> None:
    """Every run's obstacle clearances and bounds, and its stop policy: the minima and the
    "anything new?" test over all runs at once, the events of the runs with news."""
    count, n, state = stack.count, stack.n, stack.state
    clearance, touching = _clearances(stack, xy, stack.alive(dead))
    outside = stack.nobody if stack.bounds is None else outside_bounds(xy, stack.bounds)
    news = _news(stack, runs, touching, outside)
    hot = []
    if news is not None and _any(news):
        hot = [0] if count == 1 else np.flatnonzero(news.reshape(count, n).any(axis=1)).tolist()
    for m in hot:
        if m not in dead:
            sl = slice(m * n, (m + 1) * n)
            call(m, _obstacle_contacts, runs[m], t, xy[sl], clearance[sl], touching[sl], outside[sl])
    # The runs without news (and those with, again: the same values) keep this check's state.
    alive = stack.alive(dead)
    rows: Any = True if alive is None else np.repeat(alive, n)
    np.copyto(state.touching, touching, where=rows)
    if outside is not stack.nobody:  # else it stays all False
        np.copyto(state.outside, outside, where=rows)


def _clearances(stack: SafetyStack, xy: FloatArray, alive: NDArray[np.bool_] | None) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Every stacked robot's obstacle clearance where it may matter, a lower bound elsewhere,
    and which robots touch an obstacle; the runs' closest obstacle distances lowered to it."""
    radius = stack.radius
    edges = stack.edges if fast.ON and stack.count == 1 else None
    if edges is not None:  # a run alone among polygons: the bounds, distances and merge in one call
        tw: Any = fast.twins
        n = len(xy)
        bound, clearance, touching = np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_)
        floor = stack.floors()[1]
        status = tw.clearances_one(xy, stack.mons[0].aabb, stack.each_radius, floor, *edges, stack.state.min_obstacle, bound, clearance, touching)
        if status == 0:
            return bound, stack.nobody
        if status == 2:  # a closest distance of zero: its sign is numpy's min's to choose
            _lower(stack.state.min_obstacle, np.where(bound < floor, clearance, np.inf).reshape(1, -1).min(axis=1), None)
        stack.minima_changed(robot=False)
        return clearance, touching
    # Exact clearances only where they can change something: robots whose bound is below their
    # run's running minimum (they may lower it) or below zero (they may touch). Everyone else is
    # provably neither touching nor closer than a robot already seen.
    bound, below = obstacle_bounds(stack, xy)
    if not below:  # nobody's bound is below 0 either (a floor is >= 0 and never NaN): nobody touches
        return bound, stack.nobody
    floor = stack.floors()[1]
    exact = bound < floor
    if fast.ON and stack.count == 1:  # a run alone: the merge, the contacts and the minimum in one call
        tw = fast.twins
        sd = stack.world.signed_distance(xy[exact])
        clearance, touching, decided = tw.merge_clearances(bound, floor, sd, stack.each_radius, stack.state.min_obstacle)
        if not decided:  # a closest distance of zero: its sign is numpy's min's to choose
            _lower(stack.state.min_obstacle, np.where(exact, clearance, np.inf).reshape(1, -1).min(axis=1), None)
        stack.minima_changed(robot=False)
        return clearance, touching
    clearance = bound.copy()
    own = radius[exact] if isinstance(radius, np.ndarray) else radius
    clearance[exact] = stack.world.signed_distance(xy[exact]) - own
    _lower(stack.state.min_obstacle, np.where(exact, clearance, np.inf).reshape(stack.count, -1).min(axis=1), alive)
    stack.minima_changed(robot=False)
    return clearance, clearance < 0.0


def _check_one(stack: SafetyStack, run: Checked, t: float, xy: FloatArray, call: Callable[..., None]) -> NDArray[np.bool_] | None:
    """``check_members`` of a run alone (not dead): the same steps as a stack's, where a check
    that finds the same contacts as the last one (a team at rest against each other) goes
    through no per-run code at all."""
    mon, state = stack.mons[0], stack.state
    if stack.quiet is not None and fast.ON and mon.touch_key == stack.quiet[0]:
        # Most checks of a small team find nothing to report, as the last one did: one compiled
        # test says so and lowers the closest distances as the steps below would, which leave
        # everything else as it is.
        tw: Any = fast.twins
        i, j = stack.pairs  # type: ignore[misc]  # stack.quiet is made only for a team with pairs
        # Its floors are the minima's, as floors() makes them.
        quiet = tw.quiet_check(
            xy, i, j, stack.each_reach, mon.aabb, stack.each_radius, stack.quiet[1],
            state.touching, state.outside, state.paired, *stack.quiet[2], state.min_robot, state.min_obstacle,
        )  # fmt: skip
        if quiet:
            if quiet != layout.QUIET:
                stack.minima_changed(robot=bool(quiet & layout.QUIET_ROBOT_BELOW), obstacle=bool(quiet & layout.QUIET_OBSTACLE_BELOW))
            return run.stopped if run.stop_on_contact else None
    if stack.pairs is not None:
        dist, touch, below = pair_contacts(stack, xy)
        if below:
            _robot_minima(stack, dist, None)
        if touch.tobytes() != mon.touch_key:  # else the same pairs as before: nothing to report
            call(0, _robot_contacts, mon, t, xy, touch, run.emit)
    elif stack.n > 1:
        call(0, _gridded_contacts, mon, t, xy, run.emit)
    clearance, touching = _clearances(stack, xy, None)
    outside = stack.nobody if stack.bounds is None else outside_bounds(xy, stack.bounds)
    if _news_one(stack, run, touching, outside):
        call(0, _obstacle_contacts, run, t, xy, clearance, touching, outside)
    state.touching[...] = touching
    if outside is not stack.nobody:  # else it stays all False
        state.outside[...] = outside
    return run.stopped if run.stop_on_contact else None


def _news_one(stack: SafetyStack, run: Checked, touching: NDArray[np.bool_], outside: NDArray[np.bool_]) -> bool:
    """``_news`` of a run alone, as one flag: whether it has anything to report."""
    state = stack.state
    touched, out = _any(touching), outside is not stack.nobody and _any(outside)
    if not (touched or out):  # only a robot in a pair and not stopped yet may be news
        return run.stop_on_contact and _held_news(stack.mons[0], run.stopped)
    news = touching & ~state.touching
    if out:
        news |= outside & ~state.outside
    if run.stop_on_contact:
        news |= (touching | state.paired) & ~run.stopped
    return _any(news)


def _held_news(mon: SafetyMonitor, stopped: NDArray[np.bool_]) -> bool:
    """Whether a robot of the monitor's touching pairs is not ``stopped`` yet."""
    key, settled = mon.touch_key, mon.settled
    if key is not None and settled is not None and settled[0] is stopped and settled[1] == key:
        return False
    news = _any(mon.paired) and _any(mon.paired & ~stopped)
    if not news and key is not None:
        mon.settled = (stopped, key)
    return news


def _news(stack: SafetyStack, runs: Sequence[Checked], touching: NDArray[np.bool_], outside: NDArray[np.bool_]) -> NDArray[np.bool_] | None:
    """Which stacked robots have something to report (a new contact, leaving the bounds, in
    contact and not stopped yet, where the run stops on contact): only their runs go through the
    per-run code. None where no robot touches anything or is outside (the quiet ticks)."""
    state = stack.state
    stopped = stack.stopped if stack.count > 1 else runs[0].stopped if runs[0].stop_on_contact else None
    touched, out = _any(touching), outside is not stack.nobody and _any(outside)
    held = stopped is not None and (touched or _any(state.paired))
    if not (touched or out or held):
        return None
    news = touching & ~state.touching
    if out:
        news |= outside & ~state.outside
    if held:
        assert stopped is not None
        news |= (touching | state.paired) & ~stopped
    return news


def held_contacts(runs: Sequence[Checked]) -> NDArray[np.int64]:
    """(M, N): per robot of each run, the contacts it was in at the last check: one for an
    obstacle, one per robot it touched."""
    stack = SafetyStack.of(runs)
    mons, count, n, state = stack.mons, stack.count, stack.n, stack.state
    held = state.touching.reshape(count, n).astype(np.int64)
    for m in np.flatnonzero(state.paired.reshape(count, n).any(axis=1)).tolist():
        for a, b in mons[m].touching_pairs:
            held[m, a] += 1
            held[m, b] += 1
    return held


def _any(flags: NDArray[np.bool_]) -> bool:
    # count_nonzero costs a quarter of ndarray.any on the few robots of a run alone, and less
    # on many: this asks it several times a check.
    return bool(np.count_nonzero(flags))


def _lower(minima: FloatArray, values: FloatArray, alive: NDArray[np.bool_] | None) -> None:
    """``minima[m] = min(minima[m], values[m])`` for the runs ``alive`` (all when None), as
    Python's ``min`` would: a NaN value leaves the minimum as it was."""
    lower = values < minima
    if alive is not None:
        lower &= alive
    np.copyto(minima, values, where=lower)


def _each(value: float | FloatArray, size: int) -> FloatArray:
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=float), (size,)))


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
    mon.touch_key = touch.tobytes()


def _gridded_contacts(mon: SafetyMonitor, t: float, xy: FloatArray, emit: Emit) -> None:
    """One large team's robot pairs, found through the grid (``close_pairs``)."""
    low, i, j = _touching_pairs(mon, xy)
    if low < np.inf:  # some pair is closer than a cell
        mon.min_robot_distance = min(mon.min_robot_distance, low)
    pairs = set(zip(i.tolist(), j.tolist(), strict=True)) if len(i) else set()
    _report_pairs(mon, t, xy, pairs, emit)


def _touching_pairs(mon: SafetyMonitor, xy: FloatArray) -> tuple[float, NDArray[np.int64], NDArray[np.int64]]:
    """The least distance of the pairs closer than the monitor's cell (inf: none) and the
    pairs (i < j) closer than their two radii, in no particular order."""
    if fast.ON:
        # The grid, the distances and the tests in one compiled pass, with no array of the
        # close pairs (at 1,000 robots in platoons 0.05 ms a check against numpy's grid's 0.5-0.7 ms,
        # nearly all of that its calls).
        tw: Any = fast.twins
        found = tw.grid_contacts(xy, mon.cell, mon.radii)
        if found is not None:  # else a centre that is not finite or far out: numpy's grid takes it
            return found  # type: ignore[no-any-return]
    i, j, dist = close_pairs(xy, mon.cell)
    r = mon.radius
    touch = dist < (r[i] + r[j] if isinstance(r, np.ndarray) else 2.0 * r)
    return (float(dist.min()) if len(dist) else np.inf), i[touch], j[touch]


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
        mon.stack.stop(mon.row, run.stopped)
