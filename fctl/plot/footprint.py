"""Sensor footprints at chosen instants: what each robot could sense, drawn over the scene.

For each instant, one panel: obstacles, the paths so far, the robots at true size, each
follower's neighbour-sensor wedge (range and field of view from scene.json) cut by the
obstacles that occlude it, its line of sight to the target (solid when measured, dashed red
while lost or blocked), and the obstacle rays, each ending where it hit.

With the run's sensed log (``sensed.npz``, ``fctl.results.sensed_log``) rays end at their logged hits
and lines of sight show the logged result; without one, rays and wedges are cut by the
world's obstacle outlines (``fctl.plot.occlusion``). Either way no ray crosses a wall.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from fctl.errors import ParameterError
from fctl.plot.artists import draw_obstacles, draw_robots, footprint, frame_equal
from fctl.plot.figure import house_style, new_figure
from fctl.plot.occlusion import cast, visible_wedge
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE, robot_colour
from fctl.results import RunData, WorldGeometry, world_geometry
from fctl.results.sensed_log import Sensed

LOST_COLOUR = "#c62828"
HIT_COLOUR = "#6a1b9a"


def sensed_ends(sensed: Sensed, k: int | None, robot: int) -> np.ndarray:
    """The nominal far ends (M, 2) of one robot's logged rays of cast k."""
    if k is None:
        return np.zeros((0, 2))
    lo, hi = int(sensed.ray_offset[k]), int(sensed.ray_offset[k + 1])
    keep = sensed.ray_robot[lo:hi] == robot
    return sensed.end[lo:hi][keep].astype(np.float64)


def ray_directions(heading: float, rays: int, fov: float) -> np.ndarray:
    """Absolute angles of a fan of ``rays`` rays spread evenly over ``fov`` around ``heading``."""
    if rays <= 1:
        return np.array([heading])
    return heading + np.linspace(-fov / 2.0, fov / 2.0, rays)


def _mounted(x: float, y: float, heading: float, forward: float) -> tuple[float, float]:
    # Sensors sit on the robot's axis, `forward` metres ahead of the centre (the profile's mount).
    return x + forward * math.cos(heading), y + forward * math.sin(heading)


def _blocked(sensed: Sensed | None, cast_k: int | None, observer: int, target: int) -> bool | None:
    """The logged line-of-sight result observer -> target (True: blocked), None if unlogged."""
    if sensed is None or cast_k is None:
        return None
    for o, t, visible in sensed.line_of_sight(cast_k):
        if o == observer and t == target:
            return not visible
    return None


def _panel(ax: Axes, run: RunData, geometry: WorldGeometry, time: float, sensed: Sensed | None) -> None:
    k = run.tick_at(time)
    poses = run.poses(k)
    fov = run.neighbour_fov()
    fan = run.obstacle_fan()
    cast_k = sensed.cast_at(float(run.t[k])) if sensed is not None else None
    draw_obstacles(ax, geometry)
    nb_mounts, ob_mounts = run.mount_offsets("neighbour"), run.mount_offsets("obstacle")
    for i, rid in enumerate(run.robots):
        colour = robot_colour(int(rid))
        ax.plot(run.x[: k + 1, i], run.y[: k + 1, i], color=colour, alpha=0.35, linewidth=0.8)
        x, y, th = poses[i]
        if not np.isfinite(x):
            continue
        target = int(run.target[k, i])
        if target > 0:
            nx, ny = _mounted(x, y, th, float(nb_mounts[i]))
            ring = visible_wedge((nx, ny), th, fov.fov, fov.range, geometry)
            ax.add_patch(
                Polygon(
                    ring,
                    closed=True,
                    facecolor=colour,
                    edgecolor=colour,
                    alpha=0.12,
                    linewidth=0.8,
                    zorder=2,
                )
            )
            j = run.column_of(target)
            blocked = _blocked(sensed, cast_k, int(rid), target)
            lost = run.lost[k, i] > 0.5 if blocked is None else blocked
            ax.plot(
                [nx, poses[j, 0]],
                [ny, poses[j, 1]],
                color=LOST_COLOUR if lost else colour,
                linestyle="--" if lost else "-",
                linewidth=1.0,
                zorder=4,
            )
        if fan.enabled:
            if sensed is not None and cast_k is not None:
                starts, hits = sensed.rays(cast_k, int(rid))
            else:
                ox, oy = _mounted(x, y, th, float(ob_mounts[i]))
                ang = ray_directions(th, fan.rays, fan.fov)
                starts = np.repeat([[ox, oy]], len(ang), axis=0)
                dist = cast(starts, ang, fan.range, geometry)
                hits = starts + dist[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
            ax.add_collection(
                LineCollection(
                    [[tuple(a), tuple(b)] for a, b in zip(starts, hits, strict=True)],
                    colors="0.45",
                    linewidths=0.4,
                    alpha=0.6,
                    zorder=2,
                )
            )
            # A ray that hit nothing ends at its full length and gets no hit marker.
            if sensed is not None and cast_k is not None:
                lengths = np.hypot(*(sensed_ends(sensed, cast_k, int(rid)) - starts).T)
            else:
                lengths = np.full(len(starts), fan.range)
            short = np.hypot(*(hits - starts).T) < lengths - 1e-6
            ax.plot(hits[short, 0], hits[short, 1], "x", color=HIT_COLOUR, markersize=3, zorder=6)
    draw_robots(ax, poses, list(run.robots), footprint(run))
    ok = np.isfinite(poses[:, 0])
    reach = max(fov.range, fan.range if fan.enabled else 0.0) + run.robot_radius
    frame_equal(
        ax,
        poses[ok, 0].min() - reach,
        poses[ok, 0].max() + reach,
        poses[ok, 1].min() - reach,
        poses[ok, 1].max() + reach,
    )
    ax.set_title(f"t = {run.t[k]:.1f} s")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def plot_footprint(
    run: RunData,
    times: Sequence[float],
    *,
    sensed: Sensed | None = None,
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """One panel per instant in ``times`` (seconds, snapped to the last tick before each).

    Panels are laid out up to three per row; ``fig.axes`` follows ``times``.
    """
    if not times:
        raise ParameterError("footprint_times", "give at least one instant")
    span = (float(run.t[0]), float(run.t[-1]))
    bad = [t for t in times if not span[0] <= t <= span[1]]
    if bad:
        raise ParameterError(
            "footprint_times", f"{bad[0]:g} s is outside the run ({span[0]:g} to {span[1]:g} s)"
        )
    with house_style():
        fig = new_figure(size, dpi)
        cols = min(len(times), 3)
        rows = math.ceil(len(times) / cols)
        axes = fig.subplots(rows, cols, squeeze=False).ravel()
        geometry = world_geometry(run.scene)
        for ax, time in zip(axes, times, strict=False):
            _panel(ax, run, geometry, float(time), sensed)
        for ax in axes[len(times) :]:
            fig.delaxes(ax)
        handles = [
            Patch(facecolor="0.6", alpha=0.25, edgecolor="0.4", label="neighbour sensor"),
            Line2D([], [], color="0.45", linewidth=0.6, label="obstacle rays"),
            Line2D([], [], color=LOST_COLOUR, linestyle="--", label="target lost"),
            Line2D(
                [],
                [],
                color=HIT_COLOUR,
                linestyle="none",
                marker="x",
                label="ray hit (logged)" if sensed is not None else "ray hit (world outline)",
            ),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncols=4, frameon=False)
    return fig
