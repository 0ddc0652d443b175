"""The same scene in PyBullet (built by ``fctl.sim.build``) and in ``fctl.world2d``, random
horizontal rays cast through both, and the comparison (tests/world2d, bench/world2d_agreement.py).

A ray is *grazing* at tolerance eps when its outcome (the first body hit, or none) differs
between the scene with every shape's outline moved outward by eps and the scene with every
outline moved inward by eps (circles r +- eps, polygons' edges shifted along their normals,
corners mitred): moving the geometry by less than eps could change what the ray hits, so
rounding decides it. So is a ray that starts within eps of an outline (inside a convex body,
a ray sees nothing of it; just outside, it hits it at once). Grazing rays are counted, not compared. Every other ray must hit the same
body in both, and a hit's distance is compared: ``error`` is |fraction_pb - fraction_2d| x the
ray's length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.scenario.robot import RobotProfile, load_profile
from fctl.scenario.world import World, load_world
from fctl.sim import build, rays
from fctl.world2d import cast, shapes
from fctl.world2d.shapes import Shapes
from fctl.world2d.urdf import collision_solids
from fctl.world2d.world import World2D

ROOT = Path(__file__).resolve().parents[1]
WORLDS = sorted((ROOT / "worlds").glob("*.yaml"))
PROFILES = sorted((ROOT / "robots").glob("*.yaml"))
EPS = 1e-6
# PyBullet's convex ray test (GJK, btSubsimplexConvexCast) stops short of the exact surface of
# boxes and cylinders by up to about a centimetre near their edges and tangents (measured:
# bench/world2d_agreement.py); its triangle meshes are exact. Rays whose outcome depends on
# geometry moved by this much are where the two may disagree on convex bodies.
PYBULLET_EPS = 0.02
# Its hit distances on boxes stray further, near edges (worst seen over 600,000 rays: 0.069 m).
PYBULLET_ERROR = 0.1


@dataclass
class Outcome:
    """One world's comparison."""

    world: str
    rays: int
    hits: int  # rays PyBullet saw hit something
    grazing: int
    near: NDArray[np.bool_]  # per disagreeing ray: grazing at PYBULLET_EPS
    disagree: NDArray[np.int64]  # indices of non-grazing rays whose bodies differ
    error: NDArray[np.float64]  # distance errors (m) of the non-grazing hits, same body
    kind: NDArray[np.int64]  # 0 polygon-edged convex (walls, boxes, robots), 1 cylinder, 2 mesh polygon


def profiles() -> list[RobotProfile]:
    return [load_profile(p) for p in PROFILES]


def scene_poses(world: World, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
    b = world.extent()
    return np.column_stack([rng.uniform(b.xmin, b.xmax, n), rng.uniform(b.ymin, b.ymax, n), rng.uniform(-np.pi, np.pi, n)])


def random_rays(world: World, heights: list[float], count: int, rng: np.random.Generator) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    b = world.extent()
    s = np.column_stack([rng.uniform(b.xmin, b.xmax, count), rng.uniform(b.ymin, b.ymax, count), rng.choice(heights, count)])
    a = rng.uniform(-np.pi, np.pi, count)
    length = rng.uniform(0.05, 3.0, count)
    e = s.copy()
    e[:, 0] += length * np.cos(a)
    e[:, 1] += length * np.sin(a)
    return s, e


@dataclass
class Sample:
    """A shipped world with a mixed team at random poses and random rays at two heights."""

    world: World
    robots: list[tuple[Any, float]]  # (collision solids, base height) per robot, as World2D takes them
    poses: NDArray[np.float64]
    starts: NDArray[np.float64]
    ends: NDArray[np.float64]


def mixed_sample(robots: int, rays: int, rng: np.random.Generator) -> Sample:
    world = load_world(WORLDS[0])
    team = profiles()
    kinds = [team[k % len(team)] for k in range(robots)]
    solids = [(collision_solids(p.kinematic_urdf), p.wheel_radius) for p in kinds]
    poses = scene_poses(world, len(kinds), rng)
    starts, ends = random_rays(world, [0.08, 0.09], rays, rng)
    return Sample(world, solids, poses, starts, ends)


def offset(s: Shapes, eps: float) -> Shapes:
    """Every outline moved outward by eps (inward for eps < 0), corners mitred."""
    e = s.edges
    d = e[:, 2:] - e[:, :2]
    normal = np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    # The edge ending where edge k starts, in the same body: rings are stored edge after edge.
    prev = np.empty(len(e), dtype=np.int64)
    ends = {(b, float(x), float(y)): k for k, (b, x, y) in enumerate(zip(s.edge_body, e[:, 2], e[:, 3], strict=True))}
    for k in range(len(e)):
        prev[k] = ends[(int(s.edge_body[k]), float(e[k, 0]), float(e[k, 1]))]
    n1, n2 = normal[prev], normal
    miter = (n1 + n2) / (1.0 + np.sum(n1 * n2, axis=1))[:, None]
    start = e[:, :2] + eps * miter
    nxt = np.empty_like(prev)
    nxt[prev] = np.arange(len(e))
    edges = np.hstack([start, start[nxt]])
    circles = s.circles.copy()
    circles[:, 2] += eps
    return Shapes(edges, s.edge_body, s.two_sided, circles, s.circle_body)


def compare(world_path: Path, robots: int, count: int, seed: int) -> Outcome:
    rng = np.random.default_rng(seed)
    world = load_world(world_path)
    team = profiles()
    kinds = [team[k % len(team)] for k in range(robots)]
    poses = scene_poses(world, robots, rng)
    heights = sorted({h for p in team for h in (p.obstacle_mount.z, p.neighbour_mount.z)})
    starts, ends = random_rays(world, heights, count, rng)
    pb_uid, pb_frac = _pybullet(world, kinds, poses, starts, ends)
    ours = World2D(world, [(collision_solids(p.kinematic_urdf), p.wheel_radius) for p in kinds])
    ours.place(poses)
    frac, body = ours.cast(starts, ends)
    grazing = _grazing(ours, heights, starts, ends, EPS)
    length = np.hypot(*(ends[:, :2] - starts[:, :2]).T)
    plain = ~grazing
    disagree = np.flatnonzero(plain & (pb_uid != body))
    same_hit = plain & (pb_uid == body) & (body >= 0)
    error = np.abs(pb_frac - frac)[same_hit] * length[same_hit]
    m = world.obstacle_count
    n_wb = len(world.walls) + len(world.boxes)
    b = body[same_hit]
    kind = np.where(b >= m, 0, np.where(b < n_wb, 0, np.where(b < n_wb + len(world.cylinders), 1, 2)))
    near = _grazing(ours, heights, starts[disagree], ends[disagree], PYBULLET_EPS)
    return Outcome(world.name, count, int((pb_uid >= 0).sum()), int(grazing.sum()), near, disagree, error, kind)


def _grazing(ours: World2D, heights: list[float], starts: NDArray[np.float64], ends: NDArray[np.float64], eps: float) -> NDArray[np.bool_]:
    grazing = np.zeros(len(starts), dtype=np.bool_)
    for z in heights:
        rows = np.flatnonzero(starts[:, 2] == z)
        if not len(rows):
            continue
        whole = _scene_shapes(ours, z)
        ray2 = np.hstack([starts[rows, :2], ends[rows, :2]])
        grazing[rows] = _outcome(offset(whole, eps), ray2) != _outcome(offset(whole, -eps), ray2)
        grazing[rows] |= _near_outline(ray2[:, :2], whole, eps)
    return grazing


def _near_outline(points: NDArray[np.float64], s: Shapes, eps: float) -> NDArray[np.bool_]:
    """Whether each point (P, 2) lies within eps of an edge or a circle's rim."""
    near = np.zeros(len(points), dtype=np.bool_)
    a, d = s.edges[:, :2], s.edges[:, 2:] - s.edges[:, :2]
    for lo in range(0, len(points), 2048):
        p = points[lo : lo + 2048, None, :]
        u = np.clip(np.sum((p - a) * d, axis=2) / np.sum(d * d, axis=1), 0.0, 1.0)
        gap = np.hypot(*np.moveaxis(p - (a + u[..., None] * d), 2, 0))
        rim = np.abs(np.hypot(*np.moveaxis(p - s.circles[:, :2], 2, 0)) - s.circles[:, 2])
        near[lo : lo + 2048] = (gap <= eps).any(axis=1) | (rim <= eps).any(axis=1)
    return near


def _pybullet(world: World, kinds: list[RobotProfile], poses: NDArray[np.float64], starts: NDArray[np.float64], ends: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    client = build.connect(1 / 240, 10)
    try:
        scene = build.build_scene(client, world, kinds[0], poses, kinematic=True, profiles=kinds)
        build.p.performCollisionDetection(physicsClientId=client)
        hits = rays.cast(client, starts, ends)
    finally:
        build.p.disconnect(physicsClientId=client)
    # PyBullet's body ids to fctl.world2d's indices: obstacles, then robots; the ground is -2.
    index = {uid: k for k, uid in enumerate((*scene.obstacles, *scene.robots))}
    index[-1] = -1
    if scene.ground is not None:
        index[scene.ground] = -2
    return np.array([index[u] for u in hits.uid.tolist()], dtype=np.int64), hits.fraction


def _scene_shapes(w: World2D, z: float) -> Shapes:
    layers = [b for b in (w.static_layer(z), w.robot_layer(z)) if b is not None]
    return shapes.concat([b.shapes for b in layers])


def _outcome(s: Shapes, ray2: NDArray[np.float64]) -> NDArray[np.int64]:
    if not s.count:
        return np.full(len(ray2), -1, dtype=np.int64)
    return cast.first_hits(ray2, [cast.each_primitive(s, 0.5)])[1]
