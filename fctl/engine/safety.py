"""Collisions and clearances: footprint circles against each other and the world's obstacles.

Measured geometrically in the plane, identically in both dynamics modes: a robot is a circle of
its profile's radius; two robots collide when their centres are closer than two radii; a robot
hits an obstacle when its centre is closer than one radius to the obstacle's outline.

Pairs of robots are found with a uniform grid (cells of ``CELL`` metres, ``fctl.sensing.grid``), so large teams cost
O(N) per check instead of O(N^2); small teams use all pairs directly.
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

    def __init__(self, world: Any, radius: float | FloatArray, n: int) -> None:
        self.world = world
        self.bounds = getattr(world, "bounds", None)
        self.out_of_bounds = 0
        self.radius = radius
        self.n = n
        self.collisions = 0
        self._pairs: set[tuple[int, int]] = set()
        self.cell = max(CELL, 2.0 * float(np.max(radius)))
        # Axis-aligned boxes around every obstacle outline: a cheap lower bound on the distance
        # to it, so the exact (edges x robots) distance is computed only for robots that may be
        # the closest or touching.
        rings, circles = world.outlines()
        boxes = [(r[:, 0].min(), r[:, 1].min(), r[:, 0].max(), r[:, 1].max()) for r in rings]
        boxes += [(x - rr, y - rr, x + rr, y + rr) for x, y, rr in circles]
        self.aabb = np.array(boxes, dtype=float).reshape(-1, 4)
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
        # Nobody is outside a world without bounds: one read-only row of False for every check.
        self.inside = np.zeros(self.count * self.n, dtype=bool)
        self.inside.flags.writeable = False
        self._floors: tuple[FloatArray, FloatArray] | None = None  # floors(), while the minima stand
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
        if self._floors is None:
            per = 0 if self.pairs is None else len(self.pairs[0]) // self.count
            state = self.state
            self._floors = np.repeat(state.min_robot, per), np.repeat(np.maximum(state.min_obstacle, 0.0), self.n)
        return self._floors

    def minima_changed(self) -> None:
        self._floors = None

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
    i, j = stack.pairs
    dist = pair_distances(xy, i, j)
    touch = dist < stack.reach
    per = len(i) // count
    if _any(dist < stack.floors()[0]):  # else no run's minimum changes
        _lower(state.min_robot, dist.reshape(count, per).min(axis=1), stack.alive(dead))
        stack.minima_changed()
    hot = []
    if _any(touch) or _any(state.paired):
        hot = [0] if count == 1 else np.flatnonzero(touch.reshape(count, per).any(axis=1) | state.paired.reshape(count, n).any(axis=1)).tolist()
    for m in hot:
        if m not in dead:
            call(m, _robot_contacts, stack.mons[m], t, xy[m * n : (m + 1) * n], touch[m * per : (m + 1) * per], runs[m].emit)


def _obstacle_phase(stack: SafetyStack, runs: Sequence[Checked], t: float, xy: FloatArray, call: Callable[..., None], dead: Collection[int]) -> None:
    """Every run's obstacle clearances and bounds, and its stop policy: the minima and the
    "anything new?" test over all runs at once, the events of the runs with news."""
    count, n, state, radius = stack.count, stack.n, stack.state, stack.radius
    # Exact clearances only where they can change something: robots whose bound is below their
    # run's running minimum (they may lower it) or below zero (they may touch). Everyone else is
    # provably neither touching nor closer than a robot already seen.
    bound = stack.mons[0].clearance_lower_bound(xy)
    bound -= radius
    exact = bound < stack.floors()[1]
    clearance = bound
    if _any(exact):
        clearance = bound.copy()
        own = radius[exact] if isinstance(radius, np.ndarray) else radius
        clearance[exact] = stack.world.signed_distance(xy[exact]) - own
        _lower(state.min_obstacle, np.where(exact, clearance, np.inf).reshape(count, n).min(axis=1), stack.alive(dead))
        stack.minima_changed()
    touching = clearance < 0.0
    outside = stack.inside if stack.bounds is None else outside_bounds(xy, stack.bounds)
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
    if outside is not stack.inside:  # else it stays all False
        np.copyto(state.outside, outside, where=rows)


def _news(stack: SafetyStack, runs: Sequence[Checked], touching: NDArray[np.bool_], outside: NDArray[np.bool_]) -> NDArray[np.bool_] | None:
    """Which stacked robots have something to report (a new contact, leaving the bounds, in
    contact and not stopped yet, where the run stops on contact): only their runs go through the
    per-run code. None where no robot touches anything or is outside (the quiet ticks)."""
    state = stack.state
    stopped = stack.stopped if stack.count > 1 else runs[0].stopped if runs[0].stop_on_contact else None
    touched, out = _any(touching), outside is not stack.inside and _any(outside)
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
        mon.stack.stop(mon.row, run.stopped)
