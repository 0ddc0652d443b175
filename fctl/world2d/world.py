"""``World2D``: a scene of obstacles and posed robots, cut at whatever heights rays are cast.

Bodies are numbered as ``fctl.sim.build`` creates them, less the ground: obstacles 0..M-1
(walls, boxes, cylinders, polygons), then robots M..M+N-1, all moved by ``first_id`` in what
``cast`` reports (1 where PyBullet's ground, never hit by a horizontal ray, comes first). The
obstacles at a height are cut and binned once; the robots' footprints are placed and re-binned
at the first cast at a height after ``place``. A small cast on the compiled kernel does that
and casts every ray in one call (``compiled.cast_scene``), by a plan of its heights kept from
tick to tick.

Typical use::

    w = World2D(world, [(solids, base_z)] * n)      # solids: fctl.world2d.urdf.collision_solids
    w.place(poses)                                  # (N, 3) base-frame poses
    fraction, body = w.cast(starts, ends)           # (R, 3) points; -1 and 1.0 for no hit
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.errors import FctlError
from fctl.geometry import FloatArray
from fctl.scenario.world import World
from fctl.world2d import cast as reference
from fctl.world2d import grid as grids
from fctl.world2d import section, shapes, threads
from fctl.world2d.cast import Binned
from fctl.world2d.shapes import Shapes
from fctl.world2d.urdf import Solid

KERNELS = ("auto", "numpy", "numba")
# Static cells are about twice an obstacle edge's typical length, within these bounds (m):
# finer and a ray walks many empty cells, coarser and a cell holds many edges.
STATIC_CELL = (0.25, 4.0)
# A robot cell is this many footprint radii: a robot then lies in at most four cells.
ROBOT_CELL_RADII = 4.0
# Rays a robot layer casts as one bundle (``Binned.bundle``): four neighbouring rays of a fan
# span a sector whose box holds a few robots, which each ray culls by their discs faster than
# it walks its cells (a whole 16-ray fan's box holds too many for each ray to test them all).
ROBOT_BUNDLE = 4
HEIGHT_RUNS = 16  # runs of one ray height cast as slices; beyond, the rays are grouped by height
# Plans of small casts kept (one per ray count: a tick's sensors give one count, or a few when
# they sample at different rates); past this many, planning starts afresh, so memory stays bounded.
MAX_PLANS = 16
# Rays of a chunk a compiled cast is shared out in (threads.chunks: casts of at least twice as
# many split). A hand-over costs tens of microseconds, and far more where the thread waits for a
# core: on this shared 2-core machine at load 2-4, 2 threads lost to 1 at both 1,000 robots
# (16,999 rays: 1.14 -> 1.32 ms a cast, upper quartile 5.3 ms) and 10,000 (24.6 -> 26.4 ms)
# (`python bench/cast_threads.py --sizes 1000 10000`). So a 1,000-robot cast, which a free core
# could cut by half a millisecond at most, stays on one thread (and is one compiled call,
# ``compiled.cast_scene``); a 10,000-robot fan (170,000 rays) is still shared: on a quiet machine
# (load 0.35) two threads cast it in 8.9 ms against one's 12.1 (`... --sizes 10000 --shared-from 16384`).
SHARED_FROM = 16_384


def numba_kernel(kind: str = "auto") -> ModuleType | None:
    """``fctl.world2d.compiled`` where ``kind`` asks for it and numba imports, else None."""
    if kind not in KERNELS:
        raise FctlError(f"kernel {kind!r}: expected one of {', '.join(KERNELS)}")
    if kind == "numpy":
        return None
    try:
        return importlib.import_module("fctl.world2d.compiled")
    except ImportError:
        if kind == "numba":
            raise FctlError("the numba kernel needs numba (pip install 'fctl[fast]')") from None
        return None


class TiltedRays(FctlError):
    """A cast with a ray whose start and end are at different heights."""

    def __init__(self) -> None:
        super().__init__("the 2-D world casts horizontal rays only (start and end at one height)")


class World2D:
    """Obstacles of ``world`` and one robot per entry of ``robots``: (solids, base height)."""

    def __init__(
        self,
        world: World,
        robots: Sequence[tuple[tuple[Solid, ...], float]],
        kernel: str = "auto",
        members: int = 1,
        first_id: int = 0,
    ) -> None:
        self.world = world
        self.first_id = first_id
        self.first_robot = world.obstacle_count
        self._kinds: list[tuple[tuple[Solid, ...], float]] = []
        index: list[int] = []
        for robot in robots:
            if robot not in self._kinds:
                self._kinds.append(robot)
            index.append(self._kinds.index(robot))
        self._kind_of = np.array(index, dtype=np.int64)
        self._static: dict[float, Binned | None] = {}
        # Heights that cut the obstacles alike share one layer (a fan and a sight line a few
        # centimetres apart), so a tick's cast meets the same arrays at both.
        self._static_cuts: dict[bytes, Binned] = {}
        # The robots binned, by footprint: heights that cut every kind alike (the obstacle fan
        # and the line of sight through one chassis) share one binning a tick.
        self._robots: dict[tuple[bytes, ...], Binned | None] = {}
        self._footprints: dict[float, tuple[bytes, ...]] = {}
        self._templates: dict[tuple[int, float], Shapes] = {}
        self._layouts: dict[tuple[bytes, ...], _Layout | None] = {}
        self._poses = np.zeros((len(robots), 3))
        self._numba = numba_kernel(kernel)
        # A stacked group's world (``members`` > 1): the robots are the members' teams one after
        # another, each numbered as in its own world, and a ray sees only its own member's
        # robots (``cast``'s ``ray_members``). Only the compiled walk knows members.
        self.members = members
        per = len(robots) // members
        if members > 1 and (per * members != len(robots) or self._numba is None):
            raise FctlError("a world of several members needs numba and the same team size in each member")
        self._member = np.repeat(np.arange(members, dtype=np.int64), per) if members > 1 else None
        # Each robot's member for the walk (-1 in a run's own world: every ray sees it).
        self._owner = self._member if self._member is not None else np.full(len(robots), -1, dtype=np.int64)
        self._local = np.arange(len(robots), dtype=np.int64) % max(per, 1)
        self._no_members: NDArray[np.int64] | None = None
        # A small cast's plan by its ray count (``_plan``), and each robot layout's arrays for it.
        self._plans: dict[int, _Plan] = {}
        self._posings: dict[int, _Posing] = {}

    def place(self, poses: FloatArray) -> None:
        """Put the robots' base frames at ``poses`` (N, 3) of (x, y, yaw)."""
        # Contiguous, so the compiled cast takes the poses as they are, whoever made them.
        self._poses = np.ascontiguousarray(poses, dtype=float)
        self._robots.clear()

    def cast(self, starts: FloatArray, ends: FloatArray, ray_members: NDArray[np.int64] | None = None) -> tuple[FloatArray, NDArray[np.int64]]:
        """Fraction (R,) and body (R,) of each horizontal ray's first hit; ``ray_members`` (R,):
        the member each ray is cast for, in a world of several members."""
        if (ray_members is None) != (self.members == 1):
            raise FctlError("give each ray's member exactly when the world holds several members' robots")
        starts = np.ascontiguousarray(starts, dtype=float)
        ends = np.ascontiguousarray(ends, dtype=float)
        if self._numba is not None and len(starts) < 2 * SHARED_FROM:  # a cast too small to share out
            hits = self._planned_cast(starts, ends, ray_members)
            if hits is not None:
                return hits
        if not np.array_equal(starts[:, 2], ends[:, 2]):
            raise TiltedRays()
        fraction = np.ones(len(starts))
        body = np.full(len(starts), -1, dtype=np.int64)
        for z, rows in _by_height(starts[:, 2]):
            layers = [b for b in (self.static_layer(z), self.robot_layer(z)) if b is not None]
            if not layers:
                continue
            of = None if ray_members is None else ray_members[rows]
            if isinstance(rows, slice):  # a run of rays of one height: their results' views
                self._first_hits(starts[rows], ends[rows], layers, fraction[rows], body[rows], of)
            else:
                t, b = np.empty(len(rows)), np.empty(len(rows), dtype=np.int64)
                self._first_hits(starts[rows], ends[rows], layers, t, b, of)
                fraction[rows], body[rows] = t, b
        if self.first_id:  # in place: -1 (no hit) stays
            np.add(body, self.first_id, out=body, where=body >= 0)
        return fraction, body

    def _first_hits(
        self,
        starts: FloatArray,
        ends: FloatArray,
        layers: list[Binned],
        fraction: FloatArray,
        body: NDArray[np.int64],
        ray_members: NDArray[np.int64] | None = None,
    ) -> None:
        """The first hits of rays ``starts`` to ``ends`` of one height, into ``fraction`` and ``body``."""
        if self._numba is None:
            fraction[:], body[:] = reference.first_hits(np.hstack([starts[:, :2], ends[:, :2]]), layers)
            return
        if ray_members is None:
            ray_members = self._zeros(len(starts))
        fields = [ray_members, *zip(*(b.arrays for b in layers), strict=True)]
        chunks = threads.chunks(len(starts), SHARED_FROM, max(b.bundle for b in layers))
        if len(chunks) == 1:
            self._numba.first_hits(starts, ends, fraction, body, *fields)
            return
        # Every ray's hit is its own (no sum over rays): chunks cast in parallel, in slices of
        # the results, give the bits one call gives. The compiled walk releases the GIL.
        first, *rest = (
            (starts[a:b], ends[a:b], fraction[a:b], body[a:b], ray_members[a:b], *fields[1:]) for a, b in chunks
        )
        threads.run(self._numba.first_hits, first, rest)

    def _zeros(self, n: int) -> NDArray[np.int64]:
        """Every ray's member in a run's own world: n zeros, a view of an array kept."""
        if self._no_members is None or len(self._no_members) < n:
            self._no_members = np.zeros(max(n, 1), dtype=np.int64)
        return self._no_members[:n]

    def _planned_cast(self, starts: FloatArray, ends: FloatArray, ray_members: NDArray[np.int64] | None) -> tuple[FloatArray, NDArray[np.int64]] | None:
        """``cast`` in one compiled call (``compiled.cast_scene``) by the plan of its ray count,
        made anew when the rays' heights are not the plan's; None where the plan cannot be cast
        so (``_plan``) or the robots' grid is too fine for it (``cast`` then says why)."""
        assert self._numba is not None  # only the compiled kernel plans
        n = len(starts)
        members = self._zeros(n) if ray_members is None else ray_members
        fraction, body = np.empty(n), np.empty(n, dtype=np.int64)
        for fresh in (False, True):
            plan = self._plans.get(n)
            if plan is None or fresh:
                if len(self._plans) >= MAX_PLANS:
                    self._plans.clear()
                plan = self._plans[n] = self._plan(starts[:, 2])
            if plan.fixed is None:  # not one compiled call: the heights say whether to plan again
                if fresh or np.array_equal(plan.heights, starts[:, 2]):
                    return None
                continue
            status = self._numba.cast_scene(starts, ends, fraction, body, members, self.first_id, self._poses, *plan.turns(self._poses), *plan.fixed)
            if status == self._numba.CAST:
                return fraction, body
            if status == self._numba.TILTED:
                raise TiltedRays()
            if status == self._numba.TOO_FINE:
                return None
        return None

    def _plan(self, z: FloatArray) -> _Plan:
        """How rays of heights ``z`` are cast in one compiled call: runs of one height, each
        meeting one obstacle layer and one robot layout (or none), the same for all runs."""
        heights = np.array(z)
        runs = _by_height(heights)
        slices = [(h, rows) for h, rows in runs if isinstance(rows, slice)]
        statics = {id(b): b for h, _ in runs if (b := self.static_layer(h)) is not None}
        layouts = {id(la): la for h, _ in runs if (la := self._layout(h)) is not None}
        if len(slices) < len(runs) or len(statics) > 1 or len(layouts) > 1:  # heights interleaved, or layers differ
            return _Plan(heights, None, ())
        table = np.array(
            [[rows.start, rows.stop, self.static_layer(h) is not None, self._layout(h) is not None] for h, rows in slices],
            dtype=np.int64,
        ).reshape(-1, 4)
        static = next(iter(statics.values()), None) or self._no_obstacles()
        layout = next(iter(layouts.values()), None)
        posing = self._posing(layout)
        return _Plan(heights, (heights, table, *posing.fields, *static.arrays), posing.kinds)

    def _posing(self, layout: _Layout | None) -> _Posing:
        """The arrays ``compiled.cast_scene`` poses and bins the robots of ``layout`` with (its
        coordinates written over at every cast); of no robots for None."""
        key = id(layout)
        if key in self._posings:
            return self._posings[key]
        kinds = [] if layout is None else layout.kinds
        table = np.zeros((len(kinds), 8), dtype=np.int64)
        e = c = j = oe = oc = 0
        for k, (tpl, members, _) in enumerate(kinds):
            k_e, k_c, count = len(tpl.edges), len(tpl.circles), len(members)
            table[k] = (e, e + k_e, c, c + k_c, j, j + count, oe, oc)
            e, c, j, oe, oc = e + k_e, c + k_c, j + count, oe + count * k_e, oc + count * k_c
        templates = shapes.concat([tpl for tpl, _, _ in kinds])
        fixed = shapes.concat([]) if layout is None else layout.fixed
        none = np.zeros(0, dtype=np.int64)
        present = none if layout is None else layout.present
        fields = (
            table,
            templates.edges,
            templates.circles,
            np.empty_like(fixed.edges),
            np.empty_like(fixed.circles),
            fixed.edge_body,
            fixed.two_sided,
            fixed.circle_body,
            np.zeros((0, 4), dtype=np.int64) if layout is None else layout.spans,
            np.zeros((0 if layout is None else len(self._poses), 3)),
            np.zeros(0) if layout is None else layout.reach,
            np.zeros(0) if layout is None else layout.reach_present,
            present,
            none if self._member is None else self._member[present],
            self._owner,
            grids.PAD,
            1.0 if layout is None else layout.cell,
            grids.MAX_ENTRIES,
            ROBOT_BUNDLE,
        )
        posing = self._posings[key] = _Posing(fields, tuple(members for _, members, _ in kinds))
        return posing

    def _no_obstacles(self) -> Binned:
        """An empty obstacle layer: what a plan of rays that meet no obstacle passes for one."""
        return reference.each_primitive(shapes.empty(), STATIC_CELL[1])

    def static_layer(self, z: float) -> Binned | None:
        """The obstacles cut at ``z``, binned (None when none reaches that height)."""
        if z not in self._static:
            cut = section.world_section(self.world, z)
            layer = None
            if cut.count:
                key = _shapes_key(cut)
                if key not in self._static_cuts:
                    self._static_cuts[key] = reference.each_primitive(cut, _static_cell(cut))
                layer = self._static_cuts[key]
            self._static[z] = layer
        return self._static[z]

    def robot_layer(self, z: float) -> Binned | None:
        """The robots' footprints at ``z`` where ``place`` put them, binned."""
        key = self._footprint(z)
        if key not in self._robots:
            self._robots[key] = self._bin_robots(z)
        return self._robots[key]

    def _footprint(self, z: float) -> tuple[bytes, ...]:
        """Every kind's footprint at ``z`` as bytes: heights of equal footprints share a layout."""
        if z not in self._footprints:
            self._footprints[z] = tuple(_shapes_key(self.template(kind, z)) for kind in range(len(self._kinds)))
        return self._footprints[z]

    def template(self, kind: int, z: float) -> Shapes:
        """Robot kind ``kind``'s footprint at height ``z`` in its base frame."""
        key = (kind, z)
        if key not in self._templates:
            solids, base_z = self._kinds[kind]
            self._templates[key] = section.robot_section(solids, base_z, z)
        return self._templates[key]

    def _bin_robots(self, z: float) -> Binned | None:
        layout = self._layout(z)
        if layout is None:
            return None
        xy = self._poses[:, :2]
        reach = layout.reach
        members = None if self._member is None else self._member[layout.present]
        if self._numba is not None:
            grid = grids.build_discs(xy, layout.reach_present, layout.present, layout.cell, self._numba, members)
        else:
            lo = xy[layout.present] - layout.reach_present[:, None]
            hi = xy[layout.present] + layout.reach_present[:, None]
            grid = grids.build(np.hstack([lo, hi]), layout.cell, labels=layout.present, members=members)
        # Each robot's disc, grown by the grid's pad: a ray's least hit on the robot lies within
        # it whatever the rounding of the posed shapes and of the distance test.
        disc = np.column_stack([xy, reach + grids.PAD])
        return Binned(self._posed(layout), grid, layout.spans, disc, self._owner, ROBOT_BUNDLE)

    def _posed(self, layout: _Layout) -> Shapes:
        """Every robot's footprint where it stands: ``section.pose_shapes`` of each kind, or
        the compiled loop of the same arithmetic into the layout's arrays (the cosines and
        sines from numpy either way, whose sin and cos may differ from the C library's)."""
        if self._numba is None:
            parts = [section.pose_shapes(tpl, self._poses[members], bodies) for tpl, members, bodies in layout.kinds]
            return parts[0] if len(parts) == 1 else shapes.concat(parts)
        fixed = layout.fixed
        edges, circles = np.empty_like(fixed.edges), np.empty_like(fixed.circles)
        n_e = n_c = 0
        for tpl, members, _ in layout.kinds:
            p = self._poses[members]
            c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
            for template, out, first in ((tpl.edges, edges, n_e), (tpl.circles, circles, n_c)):
                if len(template):
                    self._numba.pose_points(template, p[:, 0], p[:, 1], c, s, out[first : first + len(members) * len(template)])
            n_e += len(members) * len(tpl.edges)
            n_c += len(members) * len(tpl.circles)
        return Shapes(edges, fixed.edge_body, fixed.two_sided, circles, fixed.circle_body)

    def _layout(self, z: float) -> _Layout | None:
        """What of the robot layer at ``z`` does not move with the robots (built once)."""
        key = self._footprint(z)
        if key in self._layouts:
            return self._layouts[key]
        n = len(self._poses)
        kinds: list[tuple[Shapes, NDArray[np.int64], NDArray[np.int64]]] = []
        spans = np.zeros((n, 4), dtype=np.int64)  # each robot's edges and circles: Binned.spans
        reach = np.zeros(n)
        n_e = n_c = 0
        for kind in range(len(self._kinds)):
            tpl = self.template(kind, z)
            members = np.flatnonzero(self._kind_of == kind)
            if not tpl.count or not len(members):
                continue
            kinds.append((tpl, members, self.first_robot + self._local[members]))
            k_e, k_c = len(tpl.edges), len(tpl.circles)
            order = np.arange(len(members), dtype=np.int64)
            spans[members] = np.column_stack([n_e + order * k_e, n_e + (order + 1) * k_e, n_c + order * k_c, n_c + (order + 1) * k_c])
            reach[members] = _reach(tpl)
            n_e += k_e * len(members)
            n_c += k_c * len(members)
        layout = None
        if kinds:
            present = np.flatnonzero(reach > 0.0)
            cell = ROBOT_CELL_RADII * float(reach.max())
            # The posed shapes' bodies and sides, and arrays of their sizes: all but the
            # coordinates, which _posed writes each tick.
            fixed = shapes.concat([section.pose_shapes(tpl, np.zeros((len(m), 3)), b) for tpl, m, b in kinds])
            layout = _Layout(kinds, spans, reach, present, reach[present], cell, fixed)
        self._layouts[key] = layout
        return layout


@dataclass(frozen=True)
class _Posing:
    """A robot layout's arrays as ``compiled.cast_scene`` takes them (``World2D._posing``), and
    each kind's robots, whose poses and yaws' cosines and sines a cast gives it (``turns``)."""

    fields: tuple[Any, ...]
    kinds: tuple[NDArray[np.int64], ...]


@dataclass(frozen=True)
class _Plan:
    """A small cast's plan (``World2D._plan``): the rays' heights it is for, and the fixed
    arguments of ``compiled.cast_scene`` (None: not one compiled call), with its robot kinds'
    rows."""

    heights: FloatArray
    fixed: tuple[Any, ...] | None
    kinds: tuple[NDArray[np.int64], ...]

    def turns(self, poses: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The poses of each kind's robots, kind after kind, and their yaws' cosines and sines,
        taken kind by kind as ``World2D._posed`` takes them (the same numpy calls, the same bits)."""
        if len(self.kinds) == 1:
            p = poses[self.kinds[0]]
            return p, np.cos(p[:, 2]), np.sin(p[:, 2])
        parts = [poses[members] for members in self.kinds]
        if not parts:
            return np.zeros((0, 3)), np.zeros(0), np.zeros(0)
        return np.concatenate(parts), np.concatenate([np.cos(q[:, 2]) for q in parts]), np.concatenate([np.sin(q[:, 2]) for q in parts])


@dataclass(frozen=True)
class _Layout:
    """The robot layer's fixed part: each kind's template, robots and bodies; each robot's
    slices of the posed shapes and its reach; the robots with a footprint; the cell size; the
    posed shapes' bodies and sides."""

    kinds: list[tuple[Shapes, NDArray[np.int64], NDArray[np.int64]]]
    spans: NDArray[np.int64]
    reach: FloatArray
    present: NDArray[np.int64]
    reach_present: FloatArray
    cell: float
    fixed: Shapes


def _by_height(z: FloatArray) -> list[tuple[float, slice | NDArray[np.int64]]]:
    """The rays at each height: runs of one height as slices (views, no copies: a tick casts
    its obstacle fans, then its sight lines), or, where heights alternate more often than
    ``HEIGHT_RUNS``, each height's rows."""
    if not len(z):
        return []
    cuts = np.flatnonzero(z[1:] != z[:-1]) + 1
    if len(cuts) < HEIGHT_RUNS:
        bounds = [0, *cuts.tolist(), len(z)]
        return [(float(z[lo]), slice(lo, hi)) for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]
    heights, which = np.unique(z, return_inverse=True)
    return [(h, np.flatnonzero(which == k)) for k, h in enumerate(heights.tolist())]


def _shapes_key(cut: Shapes) -> bytes:
    """Shapes as bytes: equal bytes, equal shapes of equal bodies."""
    counts = np.array([len(cut.edges), len(cut.circles)], dtype=np.int64)
    return b"".join(a.tobytes() for a in (counts, cut.edges, cut.edge_body, cut.two_sided, cut.circles, cut.circle_body))


def _reach(tpl: Shapes) -> float:
    """How far a footprint reaches from its base frame's origin."""
    e = tpl.edges.reshape(-1, 2)
    far = float(np.hypot(e[:, 0], e[:, 1]).max()) if len(e) else 0.0
    c = tpl.circles
    if len(c):
        far = max(far, float((np.hypot(c[:, 0], c[:, 1]) + c[:, 2]).max()))
    return far


def _static_cell(cut: Shapes) -> float:
    e = cut.edges
    sizes = np.concatenate([np.hypot(e[:, 2] - e[:, 0], e[:, 3] - e[:, 1]), 2.0 * cut.circles[:, 2]])
    return float(np.clip(2.0 * np.median(sizes), *STATIC_CELL))
