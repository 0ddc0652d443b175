"""The mode timeline: each robot's active mode over time as coloured bands, one row per robot."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from fctl.plot.figure import house_style, new_figure, run_name
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE, mode_colours, robot_label
from fctl.plot.swarm import draw_mode_image, is_swarm
from fctl.results import RunData
from fctl.results.files import IntArray


def mode_intervals(t: np.ndarray, codes: IntArray) -> list[tuple[float, float, int]]:
    """Stretches of constant mode as (start, end, code); code -1 (no row) is skipped.

    A stretch ends at the tick where the next begins; the last one is extended by one tick
    period so a mode held only at the final tick still has a visible width.
    """
    if t.size == 0:
        return []
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    cuts = np.flatnonzero(np.diff(codes)) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, t.size]
    edge = np.r_[t, t[-1] + dt]
    return [
        (float(edge[a]), float(edge[b]), int(codes[a]))
        for a, b in zip(starts, ends, strict=True)
        if codes[a] >= 0
    ]


def _mode_rows(ax: Axes, run: RunData, colours: dict[str, str]) -> None:
    n = run.n_robots
    for i in range(n):
        spans = mode_intervals(run.t, run.mode[:, i])
        ax.broken_barh(
            [(a, b - a) for a, b, _ in spans],
            (i - 0.4, 0.8),
            facecolors=[colours[run.mode_names[c]] for _, _, c in spans],
            edgecolors="none",
        )
    ax.set_yticks(range(n), [robot_label(int(r)) for r in run.robots])
    ax.set_ylim(n - 0.5, -0.5)


def plot_modes(
    run: RunData,
    *,
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
    title: str | None = None,
) -> Figure:
    """Bands of each robot's mode; R1 on top. ``fig.axes[0]`` holds one BrokenBarHCollection
    (or PolyCollection) per robot, in robot order; beyond ``LEGEND_ROBOTS`` robots, one image
    (a row per robot, a column per logged tick)."""
    with house_style():
        fig = new_figure(size, dpi)
        ax = fig.add_subplot()
        colours = mode_colours(run.mode_names)
        if is_swarm(run):
            draw_mode_image(ax, run, [colours[m] for m in run.mode_names])
        else:
            _mode_rows(ax, run, colours)
        if run.t[-1] > run.t[0]:  # a one-tick run keeps matplotlib's default span
            ax.set_xlim(float(run.t[0]), float(run.t[-1]))
        ax.set_xlabel("time [s]")
        ax.grid(axis="y", visible=False)
        ax.set_title(f"{run_name(run)}: modes" if title is None else title)
        used = [run.mode_names[c] for c in np.unique(run.mode[run.mode >= 0])]
        fig.legend(
            handles=[Patch(facecolor=colours[m], label=m) for m in used],
            loc="outside right upper",
            frameon=False,
            title="mode",
        )
    return fig
