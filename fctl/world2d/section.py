"""Cross-sections at a height: the world's obstacles, and a robot's collision solids.

Every obstacle stands on the ground (``fctl.scenario.world``), so at height z it is its whole
footprint when 0 < z < height and absent otherwise. A robot's solid is cut by the plane at z
above the ground, its base frame being ``base_z`` up (``fctl.sim.build`` puts it at the
wheel radius): a box with one axis vertical gives a rectangle, an upright cylinder or a sphere
a circle, a lying cylinder a rectangle. Other tilts have no such section and are refused.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fctl.errors import FctlError
from fctl.geometry import FloatArray
from fctl.scenario.world import World
from fctl.world2d import shapes
from fctl.world2d.shapes import Shapes
from fctl.world2d.urdf import Solid

# How far from vertical (or horizontal) an axis may be and still count as such: URDFs write
# a quarter turn as 1.5707963, whose cosine is 2.7e-8.
AXIS_TOLERANCE = 1e-6


def world_section(world: World, z: float) -> Shapes:
    """The obstacles cut at height ``z``, body k the k-th obstacle in ``fctl.sim.build``'s
    order (walls, boxes, cylinders, polygons)."""
    parts: list[Shapes] = []
    body = 0
    for wall in world.walls:
        if 0.0 < z < wall.height:
            parts.append(shapes.polygon(wall.corners(), body, two_sided=False))
        body += 1
    for box in world.boxes:
        if 0.0 < z < box.size[2]:
            parts.append(shapes.polygon(box.corners(), body, two_sided=False))
        body += 1
    for cyl in world.cylinders:
        if 0.0 < z < cyl.height:
            parts.append(shapes.circle(cyl.center[0], cyl.center[1], cyl.radius, body))
        body += 1
    for poly in world.polygons:
        if 0.0 < z < poly.height:
            # A triangle mesh in PyBullet: its walls are hit from inside as from outside.
            parts.append(shapes.polygon(np.asarray(poly.points, dtype=float), body, two_sided=True))
        body += 1
    return shapes.concat(parts)


def robot_section(solids: tuple[Solid, ...], base_z: float, z: float) -> Shapes:
    """A robot's footprint at height ``z`` in its base frame (x forward), every part body 0."""
    parts = [part for solid in solids if (part := _cut(solid, z - base_z)) is not None]
    return shapes.concat(parts)


def _cut(solid: Solid, h: float) -> Shapes | None:
    """The section of one solid by the plane z = h of the base frame."""
    rot, o = solid.rotation, solid.origin
    dz = h - o[2]
    if solid.kind == "sphere":
        r = solid.size[0]
        return shapes.circle(o[0], o[1], math.sqrt(r * r - dz * dz), 0) if abs(dz) < r else None
    if solid.kind == "box":
        up = [k for k in range(3) if abs(abs(rot[2, k]) - 1.0) <= AXIS_TOLERANCE]
        if not up:
            raise _tilted(solid)
        k = up[0]
        i, j = (m for m in range(3) if m != k)
        if abs(dz) >= 0.5 * solid.size[k]:
            return None
        return shapes.polygon(_rectangle(o, rot[:2, i], 0.5 * solid.size[i], 0.5 * solid.size[j]), 0, two_sided=False)
    radius, length = solid.size
    axis = rot[:, 2]
    if abs(abs(axis[2]) - 1.0) <= AXIS_TOLERANCE:  # upright: a disc
        return shapes.circle(o[0], o[1], radius, 0) if abs(dz) < 0.5 * length else None
    if abs(axis[2]) <= AXIS_TOLERANCE:  # lying: a strip as long as the cylinder
        if abs(dz) >= radius:
            return None
        half_width = math.sqrt(radius * radius - dz * dz)
        return shapes.polygon(_rectangle(o, axis[:2], 0.5 * length, half_width), 0, two_sided=False)
    raise _tilted(solid)


def _rectangle(centre: FloatArray, along: FloatArray, half_a: float, half_b: float) -> FloatArray:
    u = along / math.hypot(along[0], along[1])
    v = np.array([-u[1], u[0]])
    c = centre[:2]
    return np.array([c - half_a * u - half_b * v, c + half_a * u - half_b * v, c + half_a * u + half_b * v, c - half_a * u + half_b * v])


def _tilted(solid: Solid) -> FctlError:
    return FctlError(
        f"link {solid.link!r}: a tilted {solid.kind} has no polygonal cross-section; the 2-D "
        "world takes boxes with an axis and cylinders with their axis upright or level"
    )


def pose_shapes(template: Shapes, poses: FloatArray, bodies: NDArray[np.int64]) -> Shapes:
    """``template`` (one robot's section, body 0) placed at every pose (N, 3), the robot at
    ``poses[i]`` being body ``bodies[i]``; robot-major (robot i's edges, then robot i+1's)."""
    n = len(poses)
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    px, py = poses[:, 0:1], poses[:, 1:2]
    e = template.edges
    edges = np.empty((n, len(e), 4))
    for a in (0, 2):  # both ends of every edge
        edges[:, :, a] = px + c * e[None, :, a] - s * e[None, :, a + 1]
        edges[:, :, a + 1] = py + s * e[None, :, a] + c * e[None, :, a + 1]
    ci = template.circles
    circles = np.empty((n, len(ci), 3))
    circles[:, :, 0] = px + c * ci[None, :, 0] - s * ci[None, :, 1]
    circles[:, :, 1] = py + s * ci[None, :, 0] + c * ci[None, :, 1]
    circles[:, :, 2] = ci[None, :, 2]
    return Shapes(
        edges.reshape(-1, 4),
        np.repeat(bodies, len(e)),
        np.tile(template.two_sided, n),
        circles.reshape(-1, 3),
        np.repeat(bodies, len(ci)),
    )
