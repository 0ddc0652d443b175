"""The registered sensors' figure: every logged field against time, one line per robot.

A run with ``sensor gps = position ...`` logs ``gps.x``, ``gps.y`` ... in trajectory.csv; this
draws one panel per field, in the file's order, so that what a robot's own sensors reported can
be read beside the errors it caused. A reading holds between samples (steps) and a value a robot did not measure (NaN) leaves a gap. The
units come from scene.json (``sensors.<instance>.fields``), which the run writes from the
sensor's registration; a folder without them labels the panels by name only.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from fctl.plot.figure import house_style, new_figure, run_name
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE, FOLLOWER_COLOUR, robot_colour, robot_label
from fctl.plot.swarm import draw_bands, is_swarm
from fctl.results import RunData

UNITS = {"length": "m", "angle": "rad", "time": "s", "speed": "m/s", "angular_speed": "rad/s", "rate": "Hz"}
# More panels than this would each be a sliver; the rest are named in the title.
MAX_PANELS = 8


def field_unit(scene: Mapping[str, Any], column: str) -> str:
    """The unit of a logged sensor field (``gps.x``) as scene.json records it, or ""."""
    instance, _, name = column.partition(".")
    sensors = scene.get("sensors")
    entry = sensors.get(instance) if isinstance(sensors, Mapping) else None
    fields = entry.get("fields") if isinstance(entry, Mapping) else None
    spec = fields.get(name) if isinstance(fields, Mapping) else None
    dim = spec.get("dim") if isinstance(spec, Mapping) else None
    return UNITS.get(dim, "") if isinstance(dim, str) else ""


def _robot_steps(ax: Axes, run: RunData, values: np.ndarray) -> None:
    # A reading holds between samples: steps, not lines between samples.
    for i, rid in enumerate(run.robots.tolist()):
        ax.plot(run.t, values[:, i], color=robot_colour(int(rid)), label=robot_label(int(rid)), drawstyle="steps-post")


def plot_sensed(
    run: RunData,
    *,
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
    title: str | None = None,
) -> Figure | None:
    """Stacked panels sharing the time axis, one per logged field; None for a run that logged
    no registered sensor. ``fig.axes`` follow trajectory.csv's column order."""
    sensed = run.sensed
    if not sensed:
        return None
    names = list(sensed)[:MAX_PANELS]
    left = len(sensed) - len(names)
    with house_style():
        fig = new_figure((size[0], max(size[1], 1.4 * len(names))), dpi)
        axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
        swarm = is_swarm(run)
        bands: list[Artist] = []
        for ax, name in zip(axes, names, strict=True):
            if swarm:
                bands = bands or draw_bands(ax, run.t, sensed[name], FOLLOWER_COLOUR, "robots")
            else:
                _robot_steps(ax, run, sensed[name])
            if not np.isfinite(sensed[name]).any():
                ax.text(0.5, 0.5, "not measured", transform=ax.transAxes, ha="center", va="center")
            unit = field_unit(run.scene, name)
            ax.set_ylabel(f"{name} [{unit}]" if unit else name)
        axes[-1].set_xlabel("time [s]")
        if run.t[-1] > run.t[0]:
            axes[-1].set_xlim(float(run.t[0]), float(run.t[-1]))
        more = f" (and {left} more fields)" if left else ""
        axes[0].set_title(f"{run_name(run)}: sensor readings{more}" if title is None else title)
        handles = bands if swarm else list(axes[0].get_legend_handles_labels()[0])
        if handles:
            fig.legend(handles=handles, loc="outside right upper", frameon=False)
    return fig

