"""Drawing a big team: paths by mode, percentile bands, a mode image, bounded point counts.

Beyond ``LEGEND_ROBOTS`` robots one curve, colour and legend row per robot stops being
readable (the legend is cut after a few dozen rows, the palette repeats every ten robots) and
drawing them costs minutes at 1,000 robots. A swarm's figures instead show groups: the
leaders' paths over the followers' (each piece in the colour of its mode), the followers'
errors as a median with percentile bands, and everyone's modes as one image, robots by rows.
Paths keep at most ``MAX_PATH_POINTS`` vertices in all (``fctl.plot.decimate``), so a figure
of 10,000 robots costs about what one of 1,000 does.

Typical use::

    if is_swarm(run):
        handles = draw_bands(ax, run.t, errors[:, followers], FOLLOWER_COLOUR, "followers")
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter, MaxNLocator

from fctl.plot.decimate import kept_ticks, stride_for
from fctl.plot.style import LEGEND_ROBOTS, robot_label
from fctl.results import RunData
from fctl.results.files import FloatArray, IntArray

# Vertices of all paths together: a 6.4 in figure at 150 dpi is ~10^3 pixels wide, so this is
# hundreds of points per pixel column, far past what the eye resolves, and Agg draws it in ~1 s.
MAX_PATH_POINTS = 400_000
# Percentile bands of the followers' errors, outermost first, with the shade of each.
BANDS = ((0.0, 100.0, 0.12), (5.0, 95.0, 0.25), (25.0, 75.0, 0.45))
NO_MODE_COLOUR = "#ffffff"


def is_swarm(run: RunData) -> bool:
    """Whether the run's figures draw groups rather than one curve per robot."""
    return run.n_robots > LEGEND_ROBOTS


def mode_pieces(
    x: FloatArray, y: FloatArray, code: IntArray
) -> tuple[list[FloatArray], list[int]]:
    """One robot's path as stretches of constant mode: the (k, 2) polylines and their codes.

    Ticks without a row (NaN, code -1) are dropped; each stretch ends on the next one's first
    point, so the pieces join up.
    """
    ok = np.isfinite(x) & (code >= 0)
    x, y, code = x[ok], y[ok], code[ok]
    if x.size < 2:
        return [], []
    cuts = np.flatnonzero(np.diff(code)) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, x.size - 1]
    pieces = [
        np.column_stack([x[a : b + 1], y[a : b + 1]]) for a, b in zip(starts, ends, strict=True)
    ]
    return pieces, [int(code[a]) for a in starts]


def path_stride(run: RunData) -> int:
    """The tick stride that keeps every robot's path within MAX_PATH_POINTS vertices in all."""
    return stride_for(run.t.size, run.n_robots, MAX_PATH_POINTS)


def draw_swarm_paths(
    ax: Axes,
    run: RunData,
    columns: list[int],
    colours: list[str],
    *,
    width: float,
    zorder: float,
    stride: int,
) -> None:
    """The paths of robot ``columns`` through every ``stride``-th logged tick (and the last),
    each stretch of a mode in ``colours[mode code]``, as one LineCollection."""
    keep = kept_ticks(run.t.size, stride)
    x, y, mode = run.x[keep], run.y[keep], run.mode[keep]
    pieces: list[FloatArray] = []
    piece_colours: list[str] = []
    for i in columns:
        own, codes = mode_pieces(x[:, i], y[:, i], mode[:, i])
        pieces += own
        piece_colours += [colours[c] for c in codes]
    ax.add_collection(
        LineCollection(
            pieces, colors=piece_colours, linewidths=width, capstyle="butt", zorder=zorder
        )
    )


def switch_points(
    run: RunData, switches: Sequence[Mapping[str, Any]]
) -> tuple[FloatArray, FloatArray]:
    """Where each switch happened, linear between the logged ticks around it (vectorised:
    a swarm has thousands); NaN where either tick has no pose."""
    if not switches:
        return np.empty(0), np.empty(0)
    columns = np.array([run.column_of(int(e["robot"])) for e in switches])
    times = np.array([float(e["t"]) for e in switches])
    k = np.clip(np.searchsorted(run.t, times, side="right") - 1, 0, max(run.t.size - 2, 0))
    k1 = np.minimum(k + 1, run.t.size - 1)
    span = run.t[k1] - run.t[k]
    f = np.where(span > 0, (times - run.t[k]) / np.where(span > 0, span, 1.0), 0.0)
    f = np.clip(f, 0.0, 1.0)
    x = run.x[k, columns] + f * (run.x[k1, columns] - run.x[k, columns])
    y = run.y[k, columns] + f * (run.y[k1, columns] - run.y[k, columns])
    return x, y


def draw_bands(
    ax: Axes, t: FloatArray, values: FloatArray, colour: str, who: str
) -> list[Artist]:
    """The median of ``values`` (T, M) across its M columns per tick, over the BANDS
    percentile ranges; returns the legend handles (the median first)."""
    rows = np.isfinite(values).any(axis=1)
    handles: list[Artist] = []
    if not rows.any():
        return handles
    t, values = t[rows], values[rows]
    qs = sorted({q for lo, hi, _ in BANDS for q in (lo, hi)} | {50.0})
    levels = dict(zip(qs, np.nanpercentile(values, qs, axis=1), strict=True))
    for lo, hi, alpha in BANDS:
        ax.fill_between(t, levels[lo], levels[hi], color=colour, alpha=alpha, linewidth=0, zorder=2)
    ax.plot(t, levels[50.0], color=colour, linewidth=1.2, zorder=3)
    handles.append(Line2D([], [], color=colour, linewidth=1.2, label=f"median of {values.shape[1]} {who}"))
    for lo, hi, alpha in reversed(BANDS):
        span = "min\u2013max" if (lo, hi) == (0.0, 100.0) else f"{lo:g}\u2013{hi:g} %"
        handles.append(Patch(facecolor=colour, alpha=alpha, label=span))
    return handles


def draw_mode_image(ax: Axes, run: RunData, colours: list[str]) -> None:
    """Every robot's mode over time as one image: a row per robot (R1 on top), a column per
    logged tick, white where a robot has no row."""
    none = len(colours)
    codes = np.where(run.mode >= 0, run.mode, none).T  # (N, T)
    dt = float(np.median(np.diff(run.t))) if run.t.size > 1 else 1.0
    ax.imshow(
        codes,
        cmap=ListedColormap([*colours, NO_MODE_COLOUR]),
        vmin=-0.5,
        vmax=none + 0.5,
        aspect="auto",
        interpolation="nearest",
        extent=(float(run.t[0]), float(run.t[-1]) + dt, run.n_robots - 0.5, -0.5),
    )
    robots = [int(r) for r in run.robots]

    def label(value: float, _pos: int) -> str:
        i = int(round(value))
        return robot_label(robots[i]) if 0 <= i < len(robots) else ""

    ax.yaxis.set_major_locator(MaxNLocator(nbins=8, integer=True))
    ax.yaxis.set_major_formatter(FuncFormatter(label))
    ax.set_ylabel(f"robot ({run.n_robots})")
    ax.grid(visible=False)  # grid lines would read as mode changes on the image
