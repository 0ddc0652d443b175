"""Creating and saving figures: Agg canvases, the house rc style, PNG/SVG/PDF output.

Figures are built as ``matplotlib.figure.Figure`` objects on an explicit Agg canvas rather
than through pyplot: no global figure registry to leak, no backend to switch process-wide,
and no display is needed. Callers get the Figure back to inspect or save.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, cast

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fctl.errors import FctlError, ParameterError
from fctl.plot.style import RC_PARAMS
from fctl.results.record import naming

FORMATS = ("png", "svg", "pdf")


@contextmanager
def house_style() -> Iterator[None]:
    """The fctl rc parameters for the duration of a figure's construction or saving."""
    # Any: matplotlib types rc keys as a Literal of every known name.
    with matplotlib.rc_context(cast(Any, dict(RC_PARAMS))):
        yield


def new_figure(size: tuple[float, float], dpi: float) -> Figure:
    """An empty Figure of ``size`` inches at ``dpi`` with constrained (tight) layout.

    Constrained layout, unlike ``bbox_inches="tight"``, keeps the saved image exactly
    ``size * dpi`` pixels, so a figure drops into a paper template at the size asked for.
    """
    w, h = size
    if w <= 0 or h <= 0 or dpi <= 0:
        raise ParameterError(
            "size", f"figure size and dpi must be positive, got {size} at {dpi} dpi"
        )
    fig = Figure(figsize=(w, h), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


LEGENDS = ("outside", "inside", "none")


def place_legend(fig: Figure, where: str) -> Figure:
    """Keep the figure's legend outside the axes (as drawn), move it inside the first axes
    (``best`` spot), or remove it (``none``); returns ``fig``."""
    if where not in LEGENDS:
        raise ParameterError("legend", f"unknown placement {where!r}; choose from {', '.join(LEGENDS)}")
    if where == "outside" or not fig.legends:
        return fig
    legends = list(fig.legends)
    for legend in legends:
        legend.remove()
    if where == "inside" and fig.axes:
        legend = legends[0]
        handles = [h for h in legend.legend_handles if h is not None]
        labels = [t.get_text() for t in legend.get_texts()]
        title = legend.get_title().get_text() or None
        with house_style():
            fig.axes[0].legend(handles, labels, loc="best", title=title, fontsize="small")
    return fig


def check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    """Normalise ``formats`` ("PNG", ".svg") and refuse any fctl does not write."""
    out = tuple(dict.fromkeys(f.lower().lstrip(".") for f in formats))
    bad = [f for f in out if f not in FORMATS]
    if bad or not out:
        raise ParameterError(
            "formats",
            f"unsupported {', '.join(bad) or 'empty list'}; choose from {', '.join(FORMATS)}",
        )
    return out


def run_name(run: Any) -> str:
    """What a run's figure titles call it: its mission's name (summary.json, else the
    ``mission NAME`` scene.json records), not its folder's (a batch's folders are all called
    ``seed=N`` or ``default``)."""
    for record in ("summary", "scene"):
        try:
            name = getattr(run, record).get("name")
        except FctlError:  # a damaged file: the next one names it, else the folder does
            continue
        if isinstance(name, str) and name:
            return name
    return str(run.path.name)


def save_figure(fig: Figure, out_dir: Path, name: str, formats: Sequence[str]) -> list[Path]:
    """Write ``out_dir/name.<fmt>`` for each format; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    with house_style():
        for fmt in check_formats(formats):
            path = out_dir / f"{name}.{fmt}"
            tmp = path.with_name(path.name + ".part")
            # Under a temporary name: an interrupt or a full disk never leaves half a figure.
            try:
                with naming(path):
                    # dpi=fig.dpi: the savefig.dpi rc default would otherwise override the figure's.
                    fig.savefig(tmp, format=fmt, dpi=fig.dpi)
                    os.replace(tmp, path)
            finally:
                tmp.unlink(missing_ok=True)
            paths.append(path)
    return paths
