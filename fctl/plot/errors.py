"""The formation-error figure: per follower, d - d0, beta - beta0 and gamma against time.

These are the quantities the paper's propositions are about (serial tracking drives
d - d0 and beta - beta0 to zero; gamma only for straight leader motion), so each gets its own
panel with a zero line. Mode switches are vertical lines in the colour of the robot that
switched, so a transient can be matched to the switch that caused it.
"""

from __future__ import annotations

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from fctl.geometry import wrap
from fctl.plot.figure import house_style, new_figure, run_name
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE, FOLLOWER_COLOUR, robot_colour, robot_label
from fctl.plot.swarm import draw_bands, is_swarm
from fctl.results import RunData

PANELS = (
    ("d_err", r"$d - d_0$ [m]"),
    ("beta_err", r"$\beta - \beta_0$ [rad]"),
    ("gamma", r"$\gamma$ [rad]"),
)


def formation_errors(run: RunData) -> dict[str, np.ndarray]:
    """(T, N) arrays ``d_err`` = d - d0, ``beta_err`` = wrap(beta - beta0), ``gamma``."""
    return {
        "d_err": run.d - run.d0,
        # Bearings live on the circle: an error of 2 pi - 0.1 rad is really -0.1 rad.
        "beta_err": np.where(np.isfinite(run.beta - run.beta0), wrap(run.beta - run.beta0), np.nan),
        "gamma": run.gamma,
    }


def _target_of(run: RunData, column: int) -> int:
    # The id a follower tracks most of the run; the formation graph may change with a mode.
    targets = run.target[:, column]
    targets = targets[targets > 0]
    return int(np.bincount(targets).argmax()) if targets.size else 0


def _follower_lines(ax: Axes, run: RunData, values: np.ndarray, followers: list[int]) -> None:
    for i in followers:
        rid = int(run.robots[i])
        ax.plot(
            run.t,
            values[:, i],
            color=robot_colour(rid),
            label=f"{robot_label(rid)} \u2192 {robot_label(_target_of(run, i))}",
            zorder=3,
        )


def plot_errors(
    run: RunData,
    *,
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
    title: str | None = None,
) -> Figure:
    """Three stacked panels sharing the time axis, one line per follower (beyond
    ``LEGEND_ROBOTS`` robots, the followers' median and percentile bands).

    ``fig.axes`` are the d, beta and gamma panels in that order.
    """
    with house_style():
        fig = new_figure(size, dpi)
        axes = fig.subplots(len(PANELS), 1, sharex=True, squeeze=False)[:, 0]
        errors = formation_errors(run)
        followers = run.followers()
        swarm = is_swarm(run)
        bands: list[Artist] = []
        for ax, (key, label) in zip(axes, PANELS, strict=True):
            ax.axhline(0.0, color="0.3", linewidth=0.6, zorder=1)
            if swarm:
                drawn = draw_bands(ax, run.t, errors[key][:, followers], FOLLOWER_COLOUR, "followers")
                bands = bands or drawn
            else:
                _follower_lines(ax, run, errors[key], followers)
            ax.set_ylabel(label)
        switches = run.transitions()
        # A swarm's robots often switch together: one line per distinct time, in grey.
        times = sorted({float(e["t"]) for e in switches}) if swarm else [float(e["t"]) for e in switches]
        lines = ["0.5"] * len(times) if swarm else [robot_colour(int(e["robot"])) for e in switches]
        for ax in axes:
            # One vlines collection per panel: hundreds of switches stay one artist.
            ax.vlines(
                times,
                0.0,
                1.0,
                transform=ax.get_xaxis_transform(),
                colors=lines,
                linestyles=":",
                linewidths=0.9,
                zorder=2,
            )
        axes[-1].set_xlabel("time [s]")
        if run.t[-1] > run.t[0]:  # a one-tick run keeps matplotlib's default span
            axes[-1].set_xlim(float(run.t[0]), float(run.t[-1]))
        if not followers:
            axes[0].text(
                0.5, 0.5, "no followers in this run", transform=axes[0].transAxes, ha="center"
            )
        axes[0].set_title(f"{run_name(run)}: formation errors" if title is None else title)
        handles = bands if swarm else list(axes[0].get_legend_handles_labels()[0])
        if switches:
            handles.append(Line2D([], [], color="0.5" if swarm else "0.3", linestyle=":", label="mode switch"))
        if handles:
            fig.legend(handles=handles, loc="outside right upper", frameon=False)
    return fig
