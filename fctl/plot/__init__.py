"""Figures from a run directory: trajectories, formation errors, modes, sensor footprints,
an animated GIF, and batch aggregates.

Importing ``fctl.plot`` does not import matplotlib; the names below load their module on first
use (PEP 562), so ``fctl.render`` and the CLI can use ``fctl.plot.style`` and
``fctl.results`` (the run reader) without paying for matplotlib. Figures are drawn on Agg canvases.

Typical use::

    from fctl.plot import draw_run, load_run, plot_trajectory
    draw_run("runs/fig7", formats=("png", "pdf"))        # runs/fig7/trajectory.png, .pdf, ...
    fig = plot_trajectory(load_run("runs/fig7"))         # a matplotlib Figure to inspect
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "Run": "fctl.results.rundir",
    "load_run": "fctl.results.rundir",
    "draw_run": "fctl.plot.draw",
    "plot_trajectory": "fctl.plot.trajectory",
    "plot_errors": "fctl.plot.errors",
    "plot_modes": "fctl.plot.modes",
    "plot_footprint": "fctl.plot.footprint",
    "animate_run": "fctl.plot.animate",
    "plot_metric_vs_param": "fctl.plot.aggregate",
    "plot_heatmap": "fctl.plot.aggregate",
    "read_results": "fctl.plot.aggregate",
}

__all__ = [
    "Run",
    "animate_run",
    "draw_run",
    "load_run",
    "plot_errors",
    "plot_footprint",
    "plot_heatmap",
    "plot_metric_vs_param",
    "plot_modes",
    "plot_trajectory",
    "read_results",
]

if TYPE_CHECKING:
    from fctl.plot.aggregate import plot_heatmap, plot_metric_vs_param, read_results
    from fctl.plot.animate import animate_run
    from fctl.plot.draw import draw_run
    from fctl.plot.errors import plot_errors
    from fctl.plot.footprint import plot_footprint
    from fctl.plot.modes import plot_modes
    from fctl.plot.trajectory import plot_trajectory
    from fctl.results.rundir import Run, load_run


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fctl.plot' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
