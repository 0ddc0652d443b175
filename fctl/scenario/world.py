"""Worlds: the static obstacles, the ground and named start poses, read from YAML.

A world file holds a mapping; every key is optional except that a world read through
``from_dict`` must name itself. Lengths are metres. Obstacles stand on the ground (z = 0)::

    name: wall                     # defaults to the file name
    ground: true                   # a ground plane (needed for physics runs)
    bounds: {xmin: -1, xmax: 21, ymin: -4, ymax: 1}   # plot and camera extent only
    walls:                         # rectangles from start to end, thickness wide (centred)
      - {start: [1, -2.9], end: [20, -2.9], thickness: 0.1, height: 0.5}
    boxes:                         # size is (sx, sy, sz) before the yaw turn
      - {center: [3, 1], size: [0.4, 0.4, 0.5], yaw: 30 deg}
    cylinders:
      - {center: [5, 0], radius: 0.2, height: 0.5}
    polygons:                      # a simple polygon, extruded to `height`; any winding
      - {points: [[6, 0], [7, 0], [6.5, 1]], height: 0.5}
    starts:                        # named poses (x, y, theta)
      R1: [0, 0, 0]
      R2: [0, -0.8, 90 deg]

Angles (``yaw``, a start's theta) are radians when written as numbers and degrees when written
as text with a ``deg`` suffix (``90 deg``, ``-45deg``); ``rad`` is accepted as a suffix too.
Defaults: ``thickness`` 0.1 m, every ``height`` 0.5 m, ``yaw`` 0, ``ground`` true. Walls have no
end caps: the rectangle ends exactly at ``start`` and ``end``.

Typical use::

    world = load_world(resolve_reference("wall", "worlds", None))
    clearance = world.signed_distance(poses[:, :2]) - profile.radius
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from fctl import fast
from fctl.errors import ConfigError
from fctl.geometry import FloatArray
from fctl.scenario.yamlcheck import (
    Key,
    Node,
    Schema,
    angle,
    boolean,
    entries,
    number,
    path_or_null,
    point,
    positive,
    read,
    text,
    vector,
)
from fctl.yaml_load import load_yaml

DEFAULT_HEIGHT = 0.5
DEFAULT_THICKNESS = 0.1
# Far more than any formation scenario needs; beyond it building the scene alone takes minutes.
MAX_OBSTACLES = 10_000
MAX_STARTS = 10_000
# Polygons are checked for self-intersection pairwise and triangulated by ear clipping, both
# quadratic or worse in their size; outlines with more points belong in several polygons.
MAX_POLYGON_POINTS = 256
# Points times edges per block in signed_distance: bounds its temporaries to a few tens of MB.
_BLOCK = 1 << 18



@dataclass(frozen=True)
class Wall:
    """The rectangle from ``start`` to ``end``, ``thickness`` wide (centred), ``height`` tall."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float = DEFAULT_THICKNESS
    height: float = DEFAULT_HEIGHT

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def yaw(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    def corners(self) -> FloatArray:
        """The footprint's four corners (4, 2), counter-clockwise."""
        centre = 0.5 * (np.asarray(self.start) + np.asarray(self.end))
        return _rectangle(centre, self.length, self.thickness, self.yaw)


@dataclass(frozen=True)
class Box:
    """A box standing on the ground: ``size`` (sx, sy, sz) along its axes, turned by ``yaw``."""

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    def corners(self) -> FloatArray:
        """The footprint's four corners (4, 2), counter-clockwise."""
        return _rectangle(np.asarray(self.center), self.size[0], self.size[1], self.yaw)


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder standing on the ground."""

    center: tuple[float, float]
    radius: float
    height: float = DEFAULT_HEIGHT


@dataclass(frozen=True)
class Polygon:
    """A simple polygon (either winding, not closed) extruded from the ground to ``height``."""

    points: tuple[tuple[float, float], ...]
    height: float = DEFAULT_HEIGHT


@dataclass(frozen=True)
class Bounds:
    """The extent plots and cameras show; not an obstacle."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float


@dataclass(frozen=True)
class World:
    """Everything static in a scene. Build it with ``load_world`` or ``World.from_dict``."""

    name: str
    ground: bool = True
    walls: tuple[Wall, ...] = ()
    boxes: tuple[Box, ...] = ()
    cylinders: tuple[Cylinder, ...] = ()
    polygons: tuple[Polygon, ...] = ()
    bounds: Bounds | None = None
    starts: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    source: Path | None = None

    @property
    def obstacle_count(self) -> int:
        return len(self.walls) + len(self.boxes) + len(self.cylinders) + len(self.polygons)

    @cached_property
    def _edges(self) -> tuple[FloatArray, FloatArray, np.ndarray]:
        # Every polygonal footprint as edges a -> b, grouped by footprint; `first` holds the index
        # of each footprint's first edge, for reduceat. Computed once: a World is immutable.
        rings = self.outlines()[0]
        if not rings:
            empty = np.zeros((0, 2))
            return empty, empty, np.zeros(0, dtype=np.intp)
        a = np.concatenate([ring[:-1] for ring in rings])
        b = np.concatenate([ring[1:] for ring in rings])
        sizes = np.array([len(ring) - 1 for ring in rings])
        first = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        return a, b, first

    @cached_property
    def _circles(self) -> FloatArray:
        return np.array([[*c.center, c.radius] for c in self.cylinders], dtype=float).reshape(-1, 3)

    def polygon_edges(self) -> tuple[FloatArray, FloatArray, np.ndarray] | None:
        """Every footprint's edges a -> b and each footprint's first edge (what
        ``signed_distance`` measures against), where the world's obstacles are all polygons;
        None where it has a cylinder or no obstacle: a compiled clearance needs no more."""
        a, b, first = self._edges
        if not len(a) or len(self._circles):
            return None
        return a, b, first

    def signed_distance(self, points: ArrayLike) -> FloatArray:
        """Planar distance (P,) from each point (P, 2) to the nearest obstacle surface.

        Negative inside an obstacle (minus the distance to that obstacle's outline), +inf when
        the world has no obstacles. Overlapping obstacles combine as the minimum of their
        signed distances: exact outside, and inside it is at least the depth below the surface
        of the obstacle the point is in.
        """
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points must have shape (P, 2), got {pts.shape}")
        result = np.full(len(pts), np.inf)
        a, b, first = self._edges
        if len(a) and fast.ON:
            tw: Any = fast.twins
            result = tw.polygon_distance(pts, a, b, first)
        elif len(a):
            step = max(1, _BLOCK // len(a))
            for lo in range(0, len(pts), step):
                block = pts[lo : lo + step]
                result[lo : lo + step] = _polygon_distance(block, a, b, first)
        circles = self._circles
        if len(circles):
            d = (
                np.hypot(
                    pts[:, None, 0] - circles[None, :, 0], pts[:, None, 1] - circles[None, :, 1]
                )
                - circles[None, :, 2]
            )
            result = np.minimum(result, d.min(axis=1))
        return result

    def outlines(self) -> tuple[list[FloatArray], list[tuple[float, float, float]]]:
        """Footprints for plotting: closed polygons (K+1, 2) (first point repeated last) of the
        walls, boxes and polygons, in that order, and the cylinders as (x, y, r)."""
        rings = [w.corners() for w in self.walls] + [b.corners() for b in self.boxes]
        rings += [np.asarray(p.points, dtype=float) for p in self.polygons]
        closed = [np.vstack([ring, ring[:1]]) for ring in rings]
        return closed, [(c.center[0], c.center[1], c.radius) for c in self.cylinders]

    def extent(self, margin: float = 1.0) -> Bounds:
        """``bounds`` when given, else the box around obstacles and starts plus ``margin``."""
        if self.bounds is not None:
            return self.bounds
        rings, circles = self.outlines()
        parts = [ring for ring in rings]
        parts += [np.array([[x - r, y - r], [x + r, y + r]]) for x, y, r in circles]
        parts += [np.array([[s[0], s[1]]]) for s in self.starts.values()]
        if not parts:
            return Bounds(-margin, margin, -margin, margin)
        allp = np.vstack(parts)
        lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
        return Bounds(float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dict (angles in radians); ``from_dict`` reads it back exactly."""
        bounds = self.bounds
        return {
            "name": self.name,
            "ground": self.ground,
            "bounds": None
            if bounds is None
            else {
                "xmin": bounds.xmin,
                "xmax": bounds.xmax,
                "ymin": bounds.ymin,
                "ymax": bounds.ymax,
            },
            "walls": [
                {
                    "start": list(w.start),
                    "end": list(w.end),
                    "thickness": w.thickness,
                    "height": w.height,
                }
                for w in self.walls
            ],
            "boxes": [
                {"center": list(b.center), "size": list(b.size), "yaw": b.yaw} for b in self.boxes
            ],
            "cylinders": [
                {"center": list(c.center), "radius": c.radius, "height": c.height}
                for c in self.cylinders
            ],
            "polygons": [
                {"points": [list(p) for p in poly.points], "height": poly.height}
                for poly in self.polygons
            ],
            "starts": {name: list(pose) for name, pose in self.starts.items()},
            "source": None if self.source is None else str(self.source),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> World:
        """The world ``to_dict`` wrote, validated like a file."""
        return _parse(data, "<world dict>", default_name=None, source=None)


def load_world(path: Path) -> World:
    """Read and validate a world YAML; raises ``ConfigError`` naming the file and key path."""
    path = Path(path)
    data = load_yaml(path)
    return _parse(data, str(path), default_name=path.stem, source=path.resolve())


def _rectangle(centre: FloatArray, length: float, width: float, yaw: float) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * [length, width]
    return centre + local @ np.array([[c, s], [-s, c]])


def _polygon_distance(
    pts: FloatArray, a: FloatArray, b: FloatArray, first: np.ndarray
) -> FloatArray:
    px, py = pts[:, 0:1], pts[:, 1:2]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    ex, ey = bx - ax, by - ay
    length2 = np.maximum(ex * ex + ey * ey, 1e-300)
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / length2, 0.0, 1.0)
    dist = np.hypot(px - (ax + t * ex), py - (ay + t * ey))
    nearest = np.minimum.reduceat(dist, first, axis=1)
    # Even-odd rule: count the edges a ray from the point towards +x crosses.
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * ex / np.where(straddles, ey, 1.0)
    crossings = np.add.reduceat((straddles & (px < x_cross)).astype(np.int32), first, axis=1)
    signed = np.where(crossings % 2 == 1, -nearest, nearest)
    return signed.min(axis=1)


# ---- validation: one schema per mapping (fctl.scenario.yamlcheck), key paths in every error --

WALL: Schema = {
    "start": Key(point, required=True),
    "end": Key(point, required=True),
    "thickness": Key(positive, default=DEFAULT_THICKNESS),
    "height": Key(positive, default=DEFAULT_HEIGHT),
}
BOX: Schema = {
    "center": Key(point, required=True),
    "size": Key(vector(3, positive), required=True),
    "yaw": Key(angle, default=0.0),
}
CYLINDER: Schema = {
    "center": Key(point, required=True),
    "radius": Key(positive, required=True),
    "height": Key(positive, default=DEFAULT_HEIGHT),
}
POLYGON: Schema = {
    "points": Key(lambda node: _ring(node), required=True),
    "height": Key(positive, default=DEFAULT_HEIGHT),
}
BOUNDS: Schema = {name: Key(number, required=True) for name in ("xmin", "xmax", "ymin", "ymax")}


def _wall(node: Node) -> Wall:
    m = read(node, WALL)
    wall = Wall(start=m["start"], end=m["end"], thickness=m["thickness"], height=m["height"])
    if wall.length <= 1e-9:
        raise node.child("end").fail("start and end are the same point")
    return wall


def _box(node: Node) -> Box:
    m = read(node, BOX)
    return Box(center=m["center"], size=m["size"], yaw=m["yaw"])


def _cylinder(node: Node) -> Cylinder:
    m = read(node, CYLINDER)
    return Cylinder(center=m["center"], radius=m["radius"], height=m["height"])


def _polygon(node: Node) -> Polygon:
    m = read(node, POLYGON)
    return Polygon(points=m["points"], height=m["height"])


def _ring(node: Node) -> tuple[tuple[float, float], ...]:
    """A polygon's points: a simple ring of at least 3 distinct points, written open or closed."""
    raw = node.value
    if not isinstance(raw, list):
        raise node.fail(f"must be a list of [x, y] points, got {raw!r}")
    if len(raw) > MAX_POLYGON_POINTS + 1:
        raise node.fail(f"has {len(raw)} points; the limit is {MAX_POLYGON_POINTS}")
    points = [point(node.child(i)) for i in range(len(raw))]
    if len(points) > 1 and points[0] == points[-1]:
        points.pop()  # written closed; the first point is implied
    if len(points) < 3:
        raise node.fail(f"needs at least 3 distinct points, got {len(points)}")
    _check_simple(np.asarray(points), node.where, node.key)
    return tuple(points)


def _check_simple(ring: FloatArray, where: str, key: str) -> None:
    a = ring
    b = np.roll(ring, -1, axis=0)
    e = b - a
    lengths = np.hypot(e[:, 0], e[:, 1])
    if lengths.min() <= 1e-9:
        at = int(lengths.argmin())
        raise ConfigError(f"points[{(at + 1) % len(ring)}] repeats points[{at}]", path=where, key=key)

    # Proper crossings between edges that share no vertex: orientation tests, all pairs at once.
    def orient(p: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
        return np.sign(
            (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
            - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        )

    n = len(ring)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # the first and last edges share points[0]
    i, j = i[keep], j[keep]
    o1 = orient(a[i], b[i], a[j])
    o2 = orient(a[i], b[i], b[j])
    o3 = orient(a[j], b[j], a[i])
    o4 = orient(a[j], b[j], b[i])
    collinear = (o1 == 0) & (o2 == 0) & (o3 == 0) & (o4 == 0)
    # Edges on one line meet only where their extents overlap on both axes.
    lo_i, hi_i = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
    lo_j, hi_j = np.minimum(a[j], b[j]), np.maximum(a[j], b[j])
    overlap = np.all(np.maximum(lo_i, lo_j) <= np.minimum(hi_i, hi_j), axis=1)
    crossing = np.where(collinear, overlap, (o1 * o2 <= 0) & (o3 * o4 <= 0))
    if crossing.any():
        k = int(np.argmax(crossing))
        raise ConfigError(f"edges {i[k]} and {j[k]} cross: the polygon must be simple", path=where, key=key)
    area = 0.5 * float(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))
    if abs(area) <= 1e-9:
        raise ConfigError("the points enclose no area", path=where, key=key)


def _bounds(node: Node) -> Bounds:
    m = read(node, BOUNDS)
    b = Bounds(m["xmin"], m["xmax"], m["ymin"], m["ymax"])
    if b.xmin >= b.xmax:
        raise node.child("xmax").fail(f"xmax {b.xmax} must exceed xmin {b.xmin}")
    if b.ymin >= b.ymax:
        raise node.child("ymax").fail(f"ymax {b.ymax} must exceed ymin {b.ymin}")
    return b


def _starts(node: Node) -> dict[str, tuple[float, float, float]]:
    """Named start poses ``name: [x, y, theta]`` (theta an angle)."""
    value = node.value
    if not isinstance(value, Mapping):
        raise node.fail("must be a mapping of names to [x, y, theta]")
    if len(value) > MAX_STARTS:
        raise node.fail(f"has {len(value)} poses; the limit is {MAX_STARTS}")
    starts: dict[str, tuple[float, float, float]] = {}
    for name in value:
        if not isinstance(name, str) or not name:
            raise node.fail(f"start names must be text, got {name!r}")
        pose = node.child(name)
        if not isinstance(pose.value, list) or len(pose.value) != 3:
            raise pose.fail(f"must be [x, y, theta], got {pose.value!r}")
        starts[name] = (number(pose.child(0)), number(pose.child(1)), angle(pose.child(2)))
    return starts


OBSTACLES: dict[str, Callable[[Node], Any]] = {
    "walls": _wall,
    "boxes": _box,
    "cylinders": _cylinder,
    "polygons": _polygon,
}
TOP: Schema = {
    "name": Key(text),
    "ground": Key(boolean, default=True),
    "bounds": Key(_bounds, nullable=True),
    # Each list is only checked to be one here: its items are read after the count check.
    **{kind: Key(entries, nullable=True) for kind in OBSTACLES},
    "starts": Key(_starts, nullable=True),
}


def _parse(data: Any, where: str, *, default_name: str | None, source: Path | None) -> World:
    root = Node(data, where)
    # A world read from a file is named after it unless it says otherwise; a scene.json's world
    # (``from_dict``) must be named, and records its source.
    schema: Schema = TOP if default_name is not None else {**TOP, "source": Key(path_or_null, nullable=True)}
    m = read(root, schema, noun="a world")
    name = m["name"] if m["name"] is not None else default_name
    if name is None:
        raise root.child("name").fail("missing key")
    if m.get("source") is not None:
        source = Path(m["source"])
    lists: dict[str, list[Node]] = {kind: m[kind] or [] for kind in OBSTACLES}
    count = sum(len(items) for items in lists.values())
    if count > MAX_OBSTACLES:
        raise ConfigError(f"{count} obstacles; the limit is {MAX_OBSTACLES}", path=where)
    parsed = {kind: tuple(OBSTACLES[kind](item) for item in items) for kind, items in lists.items()}
    world = World(
        name=name,
        ground=m["ground"],
        walls=parsed["walls"],
        boxes=parsed["boxes"],
        cylinders=parsed["cylinders"],
        polygons=parsed["polygons"],
        bounds=m["bounds"],
        starts=m["starts"] or {},
        source=source,
    )
    if world.starts:
        names = list(world.starts)
        inside = world.signed_distance(np.array([world.starts[n][:2] for n in names])) < 0.0
        if inside.any():
            bad = names[int(np.argmax(inside))]
            raise root.child("starts").child(bad).fail("the pose is inside an obstacle")
    return world
