"""Which figures a run gets after it ends, and where a batch's thumbnails live; no matplotlib.

``full``: every standard figure at publication size (``fctl.plot.draw_run``: trajectory, errors,
modes), what ``fctl run`` draws. ``thumbs``: only the gallery's figures (trajectory and errors)
as small PNGs beside the data, ``<figure>.thumb.png``, drawn in a fraction of the time
(``fctl.plot.thumbs``); the full-size figures are deferred until asked for with ``fctl plot
RUN_DIR``. ``none``: no figures. ``fctl batch`` defaults to ``thumbs``: over a sweep the full
figures of every run cost more than the runs themselves, and one looks at a few of them.

Typical use::

    plot_mode(True)                  # "full": a bool is the older on/off switch
    thumbnail_name("trajectory")     # "trajectory.thumb.png"
"""

from __future__ import annotations

from typing import Literal, cast

from fctl.errors import ParameterError

PlotMode = Literal["full", "thumbs", "none"]
PLOT_MODES: tuple[PlotMode, ...] = ("thumbs", "full", "none")

# The figures the batch gallery shows per run, in its column order.
GALLERY_FIGURES = ("trajectory", "errors")


def plot_mode(value: bool | str) -> PlotMode:
    """``value`` as a PlotMode: True is ``full`` and False ``none`` (the on/off switch that
    ``RunOptions.plots`` and ``plan_batch(plots=...)`` took before the modes); else one of
    PLOT_MODES, or ParameterError."""
    if value is True:
        return "full"
    if value is False:
        return "none"
    if value not in PLOT_MODES:
        raise ParameterError(
            "plots", f"unknown plot mode {value!r}; choose from {', '.join(PLOT_MODES)}"
        )
    return cast(PlotMode, value)


def thumbnail_name(figure: str) -> str:
    """The file name of ``figure``'s thumbnail in a run directory."""
    return f"{figure}.thumb.png"
