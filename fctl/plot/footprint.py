"""Sensor footprints at chosen instants: what each robot could sense, drawn over the scene.

For each instant, one panel: obstacles, the paths so far, the robots at true size, each
follower's neighbour-sensor wedge (range and field of view from scene.json), its line of sight
to the target (solid when measured, dashed red while lost), and the obstacle ray fan. Ray
hits come from ``rays.csv`` when the run logged one; otherwise the trajectory's ``obstacle``
column (nearest hit distance) is shown as a dashed ring of that radius around the robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Wedge

from fctl.errors import ParameterError
from fctl.plot.artists import draw_obstacles, draw_robots, frame_equal
from fctl.plot.figure import house_style, new_figure
from fctl.plot.runio import RayHits, Run, WorldGeometry, world_geometry
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE, robot_colour

LOST_COLOUR = "#c62828"
HIT_COLOUR = "#6a1b9a"


def ray_directions(heading: float, rays: int, fov: float) -> np.ndarray:
    """Absolute angles of a fan of ``rays`` rays spread evenly over ``fov`` around ``heading``."""
    if rays <= 1:
        return np.array([heading])
    return heading + np.linspace(-fov / 2.0, fov / 2.0, rays)


def _mounted(x: float, y: float, heading: float, forward: float) -> tuple[float, float]:
    # Sensors sit on the robot's axis, `forward` metres ahead of the centre (the profile's mount).
    return x + forward * math.cos(heading), y + forward * math.sin(heading)


def _panel(ax: Axes, run: Run, geometry: WorldGeometry, time: float, rays: RayHits | None) -> None:
    k = run.tick_at(time)
    poses = run.poses(k)
    fov = run.neighbour_fov()
    fan = run.obstacle_fan()
    draw_obstacles(ax, geometry)
    for i, rid in enumerate(run.robots):
        colour = robot_colour(int(rid))
        ax.plot(run.x[: k + 1, i], run.y[: k + 1, i], color=colour, alpha=0.35, linewidth=0.8)
        x, y, th = poses[i]
        if not np.isfinite(x):
            continue
        target = int(run.target[k, i])
        if target > 0:
            nx, ny = _mounted(x, y, th, run.mount_offset("neighbour"))
            ax.add_patch(
                Wedge(
                    (nx, ny),
                    fov.range,
                    math.degrees(th - fov.fov / 2.0),
                    math.degrees(th + fov.fov / 2.0),
                    facecolor=colour,
                    edgecolor=colour,
                    alpha=0.12,
                    linewidth=0.8,
                    zorder=2,
                )
            )
            j = run.column_of(target)
            lost = run.lost[k, i] > 0.5
            ax.plot(
                [nx, poses[j, 0]],
                [ny, poses[j, 1]],
                color=LOST_COLOUR if lost else colour,
                linestyle="--" if lost else "-",
                linewidth=1.0,
                zorder=4,
            )
        if fan.enabled:
            ox, oy = _mounted(x, y, th, run.mount_offset("obstacle"))
            ang = ray_directions(th, fan.rays, fan.fov)
            ends = np.column_stack([ox + fan.range * np.cos(ang), oy + fan.range * np.sin(ang)])
            ax.add_collection(
                LineCollection(
                    [[(ox, oy), tuple(e)] for e in ends],
                    colors="0.45",
                    linewidths=0.4,
                    alpha=0.6,
                    zorder=2,
                )
            )
            nearest = run.obstacle[k, i]
            if rays is None and np.isfinite(nearest) and nearest < fan.range - 1e-9:
                ax.add_patch(
                    Circle(
                        (ox, oy),
                        nearest,
                        fill=False,
                        edgecolor=HIT_COLOUR,
                        linestyle=":",
                        linewidth=0.8,
                        zorder=4,
                    )
                )
    if rays is not None:
        dt = float(np.median(np.diff(run.t))) if run.t.size > 1 else 1.0
        _, hits = rays.at(float(run.t[k]), tol=dt / 2.0)
        ax.plot(hits[:, 0], hits[:, 1], "x", color=HIT_COLOUR, markersize=4, zorder=6)
    draw_robots(ax, poses, list(run.robots), run.robot_radius)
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
    run: Run,
    times: Sequence[float],
    *,
    rays: RayHits | None = None,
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
            _panel(ax, run, geometry, float(time), rays)
        for ax in axes[len(times) :]:
            fig.delaxes(ax)
        handles = [
            Patch(facecolor="0.6", alpha=0.25, edgecolor="0.4", label="neighbour sensor"),
            Line2D([], [], color="0.45", linewidth=0.6, label="obstacle rays"),
            Line2D([], [], color=LOST_COLOUR, linestyle="--", label="target lost"),
            Line2D([], [], color=HIT_COLOUR, linestyle="none", marker="x", label="ray hit")
            if rays is not None
            else Line2D([], [], color=HIT_COLOUR, linestyle=":", label="nearest hit distance"),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncols=4, frameon=False)
    return fig
