"""The trajectory figure: paths in the plane, shaded by mode, with poses and switches.

Each path is drawn twice: a wide pastel band in the colour of the mode active along it, and on
top a thin line in the robot's colour, so both "who" and "in which mode" read at a glance.
Robots are drawn at true size (footprint circle and heading triangle) every ``pose_every``
seconds; each mode switch is a diamond filled with the new mode's colour.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from fctl.plot.artists import (
    draw_bounds,
    draw_obstacles,
    draw_robots,
    footprint,
    frame_equal,
    interp_position,
)
from fctl.plot.figure import house_style, new_figure, run_name
from fctl.plot.style import (
    BOUNDS_COLOUR,
    BOUNDS_STYLE,
    DEFAULT_DPI,
    DEFAULT_SIZE,
    OBSTACLE_EDGE,
    OBSTACLE_FACE,
    SWITCH_MARKER,
    mode_colours,
    robot_colour,
    robot_label,
)
from fctl.results import RunData, run_limits, world_geometry

MODE_BAND_ALPHA = 0.55


def nice_interval(duration: float, count: int = 6) -> float:
    """A round interval (1, 2 or 5 x 10^k s) giving about ``count`` poses over ``duration``."""
    if duration <= 0:
        return 1.0
    raw = duration / count
    base = 10.0 ** np.floor(np.log10(raw))
    for step in (1.0, 2.0, 5.0, 10.0):
        if raw <= step * base:
            return float(step * base)
    return float(10.0 * base)


def _mode_bands(ax: Axes, run: RunData, column: int, colours: dict[str, str], width: float) -> None:
    # One polyline per stretch of constant mode rather than one segment per tick: the
    # collection stays small (switches + 1 pieces) even for a run of 10^5 ticks.
    x, y, code = run.x[:, column], run.y[:, column], run.mode[:, column]
    ok = np.isfinite(x) & (code >= 0)
    x, y, code = x[ok], y[ok], code[ok]
    if x.size < 2:
        return
    cuts = np.flatnonzero(np.diff(code)) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, x.size - 1]
    pieces = [
        np.column_stack([x[a : b + 1], y[a : b + 1]]) for a, b in zip(starts, ends, strict=True)
    ]
    band_colours = [colours[run.mode_names[code[a]]] for a in starts]
    ax.add_collection(
        LineCollection(
            pieces,
            colors=band_colours,
            linewidths=width,
            alpha=MODE_BAND_ALPHA,
            capstyle="butt",
            joinstyle="round",
            zorder=2,
        )
    )


def plot_trajectory(
    run: RunData,
    *,
    pose_every: float | None = None,
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
    title: str | None = None,
) -> Figure:
    """Paths, obstacles, robots at intervals and mode switches of a run, in metres.

    ``pose_every``: seconds between drawn poses (default: a round interval giving ~6);
    ``title``: None for the run's name, "" for none. The Figure's single Axes is ``fig.axes[0]``.
    """
    with house_style():
        fig = new_figure(size, dpi)
        ax = fig.add_subplot()
        geometry = world_geometry(run.scene)
        colours = mode_colours(run.mode_names)
        has_obstacles = draw_obstacles(ax, geometry)
        has_bounds = draw_bounds(ax, geometry)

        # Band width in points: about the robot's diameter at typical zoom, never hairline.
        band = 5.0
        followers = set(run.followers())
        for i, rid in enumerate(run.robots):
            _mode_bands(ax, run, i, colours, band)
            label = robot_label(int(rid)) + (" (leader)" if i not in followers else "")
            ax.plot(run.x[:, i], run.y[:, i], color=robot_colour(int(rid)), label=label, zorder=3)

        duration = float(run.t[-1] - run.t[0])
        every = pose_every if pose_every and pose_every > 0 else nice_interval(duration)
        times = np.r_[np.arange(run.t[0], run.t[-1], every), run.t[-1]]
        for time in times:
            draw_robots(ax, run.poses(run.tick_at(time)), list(run.robots), footprint(run))

        switches = run.transitions()
        for e in switches:
            column = run.column_of(int(e["robot"]))
            px, py = interp_position(run, column, float(e["t"]))
            ax.plot(
                px,
                py,
                SWITCH_MARKER,
                markersize=5,
                markerfacecolor=colours.get(str(e.get("to")), "white"),
                markeredgecolor=robot_colour(int(e["robot"])),
                markeredgewidth=0.9,
                zorder=6,
            )

        x0, x1, y0, y1 = run_limits(run, geometry, margin=3.0 * run.robot_radius)
        frame_equal(ax, x0, x1, y0, y1)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(run_name(run) if title is None else title)

        handles = list(ax.get_legend_handles_labels()[0])
        used = [run.mode_names[c] for c in np.unique(run.mode[run.mode >= 0])]
        handles += [
            Patch(facecolor=colours[m], alpha=MODE_BAND_ALPHA, label=f"mode {m}") for m in used
        ]
        if switches:
            handles.append(
                Line2D(
                    [],
                    [],
                    linestyle="none",
                    marker=SWITCH_MARKER,
                    markersize=5,
                    markerfacecolor="white",
                    markeredgecolor="black",
                    label="mode switch",
                )
            )
        if has_obstacles:
            handles.append(
                Patch(facecolor=OBSTACLE_FACE, edgecolor=OBSTACLE_EDGE, label="obstacle")
            )
        if has_bounds:
            handles.append(
                Line2D([], [], linestyle=BOUNDS_STYLE, color=BOUNDS_COLOUR, label="world bounds")
            )
        handles.append(
            Line2D(
                [],
                [],
                linestyle="none",
                marker=(3, 0, -90),
                markersize=6,
                color="0.3",
                label=f"pose every {every:g} s",
            )
        )
        fig.legend(handles=handles, loc="outside right upper", frameon=False)
    return fig
