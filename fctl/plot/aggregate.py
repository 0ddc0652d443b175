"""Figures over a batch of runs: a metric against a parameter, and a two-parameter heat map.

Rows are dicts as read from a batch's ``results.csv`` (values may be strings). Rows that
share parameter values are repeats over seeds: they are reduced to a mean and a spread
(standard deviation by default), and the individual seeds stay visible as faint dots.

Typical use::

    rows = read_results("runs/sweep/results.csv")
    plot_metric_vs_param(rows, "d0", "final_position_error", hue="dynamics")
    plot_heatmap(rows, "d0", "noise_beta", "min_robot_distance")
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib.figure import Figure

from fctl.errors import ConfigError, ParameterError, did_you_mean
from fctl.metrics import axis_label, metric_unit, parameter_unit
from fctl.plot.figure import house_style, new_figure
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE, ROBOT_PALETTE

Row = Mapping[str, Any]
Spread = Literal["std", "sem", "minmax"]


@dataclass(frozen=True)
class Summary:
    """A metric over the repeats of one parameter combination."""

    mean: float
    low: float  # mean - spread (or min)
    high: float  # mean + spread (or max)
    n: int
    values: tuple[float, ...]


def read_results(path: str | Path) -> list[dict[str, str]]:
    """A results.csv as a list of dicts, one per run."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("no such results file", path=str(p))
    with p.open(newline="") as f:
        return list(csv.DictReader(f))


def _number(value: Any) -> float | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _key(value: Any) -> float | str:
    # Parameter values compare as numbers when they are numbers ("0.5" and 0.5 are one key).
    x = _number(value)
    return x if x is not None else str(value)


def _check_columns(rows: Sequence[Row], names: Sequence[str]) -> None:
    if not rows:
        raise ParameterError("rows", "no results to plot")
    columns = set().union(*(r.keys() for r in rows))
    for name in names:
        if name not in columns:
            raise ParameterError(
                name, "not a column of the results", hint=did_you_mean(name, columns)
            )


def _sort_keys(keys: Sequence[float | str]) -> list[float | str]:
    return sorted(
        keys, key=lambda k: (isinstance(k, str), k if isinstance(k, str) else float(k), str(k))
    )


def summarise(
    rows: Sequence[Row], by: Sequence[str], metric: str, spread: Spread = "std"
) -> dict[tuple[float | str, ...], Summary]:
    """Group rows by the values of ``by`` and reduce ``metric`` over each group.

    Rows whose metric is missing or not a finite number (a failed run) are left out of the
    mean; a group with no usable value is left out entirely.
    """
    _check_columns(rows, [*by, metric])
    groups: dict[tuple[float | str, ...], list[float]] = {}
    for row in rows:
        value = _number(row.get(metric))
        if value is None:
            continue
        groups.setdefault(tuple(_key(row.get(b)) for b in by), []).append(value)
    out = {}
    for key, values in groups.items():
        a = np.asarray(values)
        mean = float(a.mean())
        if spread == "minmax":
            low, high = float(a.min()), float(a.max())
        else:
            s = float(a.std(ddof=1)) if a.size > 1 else 0.0
            if spread == "sem":
                s /= math.sqrt(a.size)
            low, high = mean - s, mean + s
        out[key] = Summary(mean, low, high, int(a.size), tuple(values))
    return out


_SPREAD_LABEL = {
    "std": "mean \u00b1 1 s.d.",
    "sem": "mean \u00b1 s.e.m.",
    "minmax": "mean, min-max",
}


def is_geometric(values: Sequence[float], min_count: int = 3) -> bool:
    """Whether sorted positive ``values`` grow by a constant ratio (0.1, 1, 10; 1, 2, 4, 8)
    that is far from 1: such a sweep reads on a log axis, where its points are evenly spaced."""
    v = np.sort(np.asarray([x for x in values], dtype=float))
    if v.size < min_count or not np.all(v > 0):
        return False
    ratios = v[1:] / v[:-1]
    return bool(ratios.min() >= 1.5 and ratios.max() / ratios.min() < 1.05)


def pooled_text(rows: Sequence[Row], by: Sequence[str], pooled: Sequence[str]) -> str:
    """What each plotted point pools: ``4 runs per point: 2 seeds x 2 values of beta_a``."""
    groups: dict[tuple[float | str, ...], list[Row]] = {}
    for row in rows:
        groups.setdefault(tuple(_key(row.get(b)) for b in by), []).append(row)
    counts = sorted({len(g) for g in groups.values()})
    runs = f"{counts[0]}" if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
    parts = []
    seeds = {str(r.get("seed")) for r in rows if r.get("seed") not in (None, "")}
    if seeds:
        parts.append(f"{len(seeds)} seed{'s' if len(seeds) != 1 else ''}")
    for name in pooled:
        values = {str(r.get(name)) for r in rows}
        parts.append(f"{len(values)} values of {name}")
    what = " x ".join(parts)
    return f"{runs} runs per point" + (f": {what}" if what else "")


def _about(subject: str) -> str:
    return f"{subject}: " if subject else ""


def plot_metric_vs_param(
    rows: Sequence[Row],
    param: str,
    metric: str,
    *,
    hue: str | None = None,
    spread: Spread = "std",
    pooled: Sequence[str] = (),
    subject: str = "",
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """``metric`` (mean over seeds, with a spread band) against ``param``, a line per ``hue``.

    ``subject`` (the mission's name) begins the title: a figure read alone says what it shows.

    ``pooled``: the other swept parameters each point averages over, named in the title with
    the seeds. Axes carry units (``fctl.metrics``); a geometric sweep (0.1, 1, 10) gets a log
    x axis. A non-numeric ``param`` is placed on evenly spaced categories.
    ``fig.axes[0].lines`` holds the mean lines, one per hue value.
    """
    by = [param] + ([hue] if hue else [])
    stats = summarise(rows, by, metric, spread)
    xs = _sort_keys(list({k[0] for k in stats}))
    numeric = all(isinstance(x, float) for x in xs)
    position = {x: (float(x) if numeric else float(i)) for i, x in enumerate(xs)}
    hues = _sort_keys(list({k[1] for k in stats})) if hue else [None]
    with house_style():
        fig = new_figure(size, dpi)
        ax = fig.add_subplot()
        for j, h in enumerate(hues):
            colour = ROBOT_PALETTE[j % len(ROBOT_PALETTE)]

            def key(x: float | str, h: float | str | None = h) -> tuple[float | str, ...]:
                return (x, h) if h is not None else (x,)

            keys = [x for x in xs if key(x) in stats]
            cells = [stats[key(x)] for x in keys]
            px = np.array([position[x] for x in keys])
            for x, c in zip(px, cells, strict=True):
                ax.plot(np.full(c.n, x), c.values, ".", color=colour, alpha=0.25, markersize=4)
            ax.fill_between(
                px,
                [c.low for c in cells],
                [c.high for c in cells],
                color=colour,
                alpha=0.2,
                linewidth=0,
            )
            label = (
                str(h)  # a mission by its name alone
                if hue == "mission"
                else f"{hue} = {h:g}"
                if isinstance(h, float)
                else (f"{hue} = {h}" if hue else _SPREAD_LABEL[spread])
            )
            ax.plot(px, [c.mean for c in cells], "o-", color=colour, markersize=4, label=label)
        if not numeric:
            ax.set_xticks([position[x] for x in xs], [str(x) for x in xs])
        elif is_geometric([float(x) for x in xs]):
            ax.set_xscale("log")
            ax.set_xticks([float(x) for x in xs], [f"{float(x):g}" for x in xs])
            ax.minorticks_off()
        ax.set_xlabel(axis_label(param, parameter_unit(param)))
        ax.set_ylabel(axis_label(metric, metric_unit(metric)))
        used = [r for r in rows if _number(r.get(metric)) is not None]
        ax.set_title(
            f"{_about(subject)}{metric} vs {param} ({_SPREAD_LABEL[spread]})\n{pooled_text(used, by, pooled)}"
        )
        ax.legend(frameon=False)
    return fig


def plot_heatmap(
    rows: Sequence[Row],
    p1: str,
    p2: str,
    metric: str,
    *,
    spread: Spread = "std",
    annotate: bool = True,
    cmap: str = "viridis",
    pooled: Sequence[str] = (),
    subject: str = "",
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Mean ``metric`` over seeds on a grid of ``p1`` (columns) by ``p2`` (rows).

    Each cell is annotated "mean / ± spread" when ``annotate``; empty cells are blank.
    ``fig.axes[0].images[0].get_array()`` is the (len(p2), len(p1)) grid of means.
    """
    stats = summarise(rows, [p1, p2], metric, spread)
    xs = _sort_keys(list({k[0] for k in stats}))
    ys = _sort_keys(list({k[1] for k in stats}))
    grid = np.full((len(ys), len(xs)), np.nan)
    half = np.full_like(grid, np.nan)
    for (a, b), cell in stats.items():
        grid[ys.index(b), xs.index(a)] = cell.mean
        half[ys.index(b), xs.index(a)] = (cell.high - cell.low) / 2.0
    with house_style():
        fig = new_figure(size, dpi)
        ax = fig.add_subplot()
        image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap=cmap, aspect="auto")
        ax.set_xticks(range(len(xs)), [f"{x:g}" if isinstance(x, float) else str(x) for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" if isinstance(y, float) else str(y) for y in ys])
        ax.set_xlabel(axis_label(p1, parameter_unit(p1)))
        ax.set_ylabel(axis_label(p2, parameter_unit(p2)))
        ax.grid(False)
        fig.colorbar(image, ax=ax, label=axis_label(f"{metric} (mean)", metric_unit(metric)))
        if annotate:
            finite = grid[np.isfinite(grid)]
            mid = float((finite.min() + finite.max()) / 2.0) if finite.size else 0.0
            for r in range(len(ys)):
                for c in range(len(xs)):
                    if np.isfinite(grid[r, c]):
                        # Dark text on the bright end of viridis, light text on the dark end.
                        ax.text(
                            c,
                            r,
                            f"{grid[r, c]:.3g}\n\u00b1{half[r, c]:.2g}",
                            ha="center",
                            va="center",
                            fontsize=7,
                            color="black" if grid[r, c] > mid else "white",
                        )
        used = [r for r in rows if _number(r.get(metric)) is not None]
        ax.set_title(
            f"{_about(subject)}{metric} ({_SPREAD_LABEL[spread]})\n{pooled_text(used, [p1, p2], pooled)}"
        )
    return fig
