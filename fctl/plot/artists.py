"""Drawing pieces shared by the trajectory, footprint and animation figures."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PatchCollection, PolyCollection
from matplotlib.patches import Circle, Polygon

from fctl.plot.style import (
    BOUNDS_COLOUR,
    BOUNDS_STYLE,
    OBSTACLE_EDGE,
    OBSTACLE_FACE,
    robot_colour,
)
from fctl.results import RunData, WorldGeometry
from fctl.results.files import FloatArray

# A robot drawn as its footprint circle with an inscribed arrowhead-shaped triangle; the
# triangle's nose sits on the circle, so the drawing is the robot's true size and heading.
_TRIANGLE = np.array([[1.0, 0.0], [-0.6, 0.65], [-0.6, -0.65]])


def footprint(run: RunData) -> float | FloatArray:
    """The radius to draw robots with: the team's, or each robot's (N,) in a mixed team."""
    return run.robot_radii if run.mixed_team else run.robot_radius


def robot_triangles(poses: FloatArray, radius: float | FloatArray) -> FloatArray:
    """(N, 3, 2) triangle vertices for (N, 3) poses (x, y, theta); ``radius`` one or (N,)."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (N, 2, 2)
    if isinstance(radius, np.ndarray):
        own = _TRIANGLE[None, :, :] * radius[:, None, None]
        return np.einsum("nij,nkj->nki", rot, own) + poses[:, None, :2]
    local = _TRIANGLE * radius
    return np.einsum("nij,kj->nki", rot, local) + poses[:, None, :2]


def robot_rings(poses: FloatArray, radius: float | FloatArray, segments: int = 32) -> FloatArray:
    """(N, segments, 2) footprint circles as polygons, so they can be moved with set_verts."""
    a = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    unit = np.column_stack([np.cos(a), np.sin(a)])
    if isinstance(radius, np.ndarray):
        return unit[None, :, :] * radius[:, None, None] + poses[:, None, :2]
    return (unit * radius)[None, :, :] + poses[:, None, :2]


def draw_obstacles(ax: Axes, geometry: WorldGeometry) -> bool:
    """Filled obstacle outlines; returns whether anything was drawn (for the legend)."""
    patches: list[Polygon | Circle] = [Polygon(p[:, :2], closed=True) for p in geometry.polygons]
    patches += [Circle((x, y), r) for x, y, r in geometry.circles]
    if not patches:
        return False
    ax.add_collection(
        PatchCollection(
            patches, facecolor=OBSTACLE_FACE, edgecolor=OBSTACLE_EDGE, linewidth=0.6, zorder=1
        )
    )
    return True


def draw_bounds(ax: Axes, geometry: WorldGeometry) -> bool:
    """The world's bounds as a dashed outline (drawn, never used as the axes' limits, so a
    robot outside them stays visible); returns whether the world has bounds."""
    if geometry.bounds is None:
        return False
    x0, y0, x1, y1 = geometry.bounds
    ax.plot(
        [x0, x1, x1, x0, x0],
        [y0, y0, y1, y1, y0],
        linestyle=BOUNDS_STYLE,
        color=BOUNDS_COLOUR,
        linewidth=0.8,
        label="_world bounds",
        zorder=0.5,
    )
    return True


def draw_robots(
    ax: Axes,
    poses: FloatArray,
    robot_ids: Sequence[int],
    radius: float | FloatArray,
    alpha: float = 0.9,
    colours: Sequence[str] | None = None,
) -> tuple[PolyCollection, PolyCollection]:
    """Robots at true size: heading triangle and footprint circle outline, robot-coloured
    (or ``colours``, one per robot). ``radius`` is the team's, or each robot's (N,) in a mixed
    team.

    Returns the (triangles, rings) collections; robots with a NaN pose are left out.
    """
    ok = np.all(np.isfinite(poses), axis=1)
    if isinstance(radius, np.ndarray):
        radius = radius[ok]
    own = colours if colours is not None else [robot_colour(int(r)) for r in robot_ids]
    shown = [c for c, keep in zip(own, ok, strict=True) if keep]
    tris = PolyCollection(
        list(robot_triangles(poses[ok], radius)),
        facecolors=shown,
        edgecolors="black",
        linewidths=0.3,
        alpha=alpha,
        zorder=5,
    )
    rings = PolyCollection(
        list(robot_rings(poses[ok], radius)),
        facecolors="none",
        edgecolors=shown,
        linewidths=0.6,
        alpha=alpha,
        zorder=5,
    )
    ax.add_collection(tris)
    ax.add_collection(rings)
    return tris, rings


def interp_position(run: RunData, column: int, time: float) -> tuple[float, float]:
    """A robot's position at ``time``, linear between logged ticks."""
    x, y = run.x[:, column], run.y[:, column]
    ok = np.isfinite(x)
    return float(np.interp(time, run.t[ok], x[ok])), float(np.interp(time, run.t[ok], y[ok]))


def frame_equal(ax: Axes, x0: float, x1: float, y0: float, y1: float) -> None:
    """Show at least [x0, x1] x [y0, y1] at equal scale, widening one axis to fill the box.

    Fixing both limits and the aspect at once makes matplotlib drop one of them with a
    warning; setting the data limits and autoscaling lets "datalim" widen the short side.
    """
    ax.set_aspect("equal", adjustable="datalim")
    ax.ignore_existing_data_limits = True
    ax.update_datalim([(x0, y0), (x1, y1)])
    ax.autoscale_view(tight=True)
