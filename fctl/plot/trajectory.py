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
    FOLLOWER_POSE_COLOUR,
    LEADER_COLOUR,
    OBSTACLE_EDGE,
    OBSTACLE_FACE,
    SWITCH_MARKER,
    mode_colours,
    robot_colour,
    robot_label,
)
from fctl.plot.swarm import draw_swarm_paths, is_swarm, mode_pieces, path_stride, switch_points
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
    pieces, codes = mode_pieces(run.x[:, column], run.y[:, column], run.mode[:, column])
    if not pieces:
        return
    ax.add_collection(
        LineCollection(
            pieces,
            colors=[colours[run.mode_names[c]] for c in codes],
            linewidths=width,
            alpha=MODE_BAND_ALPHA,
            capstyle="butt",
            joinstyle="round",
            zorder=2,
        )
    )


def _team_layers(ax: Axes, run: RunData, colours: dict[str, str], every: float) -> str:
    """Each robot's mode band, path (own colour, legend row) and poses every ``every`` s;
    returns the poses' legend text."""
    # Band width in points: about the robot's diameter at typical zoom, never hairline.
    band = 5.0
    followers = set(run.followers())
    for i, rid in enumerate(run.robots):
        _mode_bands(ax, run, i, colours, band)
        label = robot_label(int(rid)) + (" (leader)" if i not in followers else "")
        ax.plot(run.x[:, i], run.y[:, i], color=robot_colour(int(rid)), label=label, zorder=3)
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
    return f"pose every {every:g} s"


def _swarm_layers(ax: Axes, run: RunData, colours: dict[str, str]) -> str:
    """Followers' paths in their modes' colours under the leaders' dark ones, the final
    poses, switches as one scatter; the leader and follower legend rows are
    added to the axes' handles. Returns the poses' legend text."""
    followers = run.followers()
    leaders = sorted(set(range(run.n_robots)) - set(followers))
    by_code = [colours[m] for m in run.mode_names]
    stride = path_stride(run)
    draw_swarm_paths(ax, run, followers, by_code, width=0.8, zorder=2, stride=stride)
    dark = [LEADER_COLOUR] * len(by_code)
    draw_swarm_paths(ax, run, leaders, dark, width=1.6, zorder=3, stride=stride)
    ids = [int(r) for r in run.robots]
    pose_colours = [LEADER_COLOUR if i in leaders else FOLLOWER_POSE_COLOUR for i in range(run.n_robots)]
    # The final poses only: where each path starts is plain from the path, and a second set
    # of poses would hide the follower paths under outlines.
    draw_robots(ax, run.poses(run.t.size - 1), ids, footprint(run), colours=pose_colours)
    switches = run.transitions()
    if switches:
        x, y = switch_points(run, switches)
        ax.scatter(
            x,
            y,
            s=16,
            marker=SWITCH_MARKER,
            c=[colours.get(str(e.get("to")), "white") for e in switches],
            edgecolors="0.2",
            linewidths=0.5,
            zorder=6,
        )
    ax.plot([], [], color=LEADER_COLOUR, linewidth=1.6, label=_count(len(leaders), "leader"))
    # The follower row shows the colour of the first mode, the one most runs start in.
    first = by_code[0] if by_code else FOLLOWER_POSE_COLOUR
    ax.plot([], [], color=first, linewidth=0.8, label=_count(len(followers), "follower") + " (path in mode colour)")
    return f"poses at {float(run.t[-1]):g} s"


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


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

        duration = float(run.t[-1] - run.t[0])
        every = pose_every if pose_every and pose_every > 0 else nice_interval(duration)
        swarm = is_swarm(run)
        poses = _swarm_layers(ax, run, colours) if swarm else _team_layers(ax, run, colours, every)
        switches = run.transitions()

        x0, x1, y0, y1 = run_limits(run, geometry, margin=3.0 * run.robot_radius)
        frame_equal(ax, x0, x1, y0, y1)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        own = f"{run_name(run)} ({run.n_robots} robots)" if swarm else run_name(run)
        ax.set_title(own if title is None else title)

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
                label=poses,
            )
        )
        fig.legend(handles=handles, loc="outside right upper", frameon=False)
    return fig
