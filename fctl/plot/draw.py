"""Every standard figure of a run directory in one call, and the ``fctl plot`` command."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from fctl.errors import ParameterError
from fctl.plot.figure import LEGENDS, check_formats, place_legend, save_figure
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE
from fctl.results import load_run
from fctl.results.sensed_log import read_sensed


def draw_run(
    run_dir: str | Path,
    out_dir: str | Path | None = None,
    formats: Sequence[str] = ("png",),
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
    *,
    footprint_times: Sequence[float] = (),
    title: str | None = None,
    legend: str = "outside",
) -> dict[str, list[Path]]:
    """Write ``trajectory``, ``errors`` and ``modes`` (``footprint`` when times are given,
    ``sensors`` when the run logged registered sensors' fields).

    ``out_dir`` defaults to the run directory itself. Each figure is written once per format
    (png, svg, pdf) at ``size`` inches and ``dpi``; returns {figure name: paths written}.
    ``title``: None for each figure's own title, "" for none, else this text on every figure;
    ``legend``: ``outside`` (beside the axes), ``inside`` or ``none``.
    """
    from fctl.plot.errors import plot_errors
    from fctl.plot.footprint import plot_footprint
    from fctl.plot.modes import plot_modes
    from fctl.plot.sensed import plot_sensed
    from fctl.plot.trajectory import plot_trajectory

    fmts = check_formats(formats)
    run = load_run(run_dir)
    out = Path(out_dir) if out_dir is not None else run.path
    if legend not in LEGENDS:
        raise ParameterError("legend", f"unknown placement {legend!r}; choose from {', '.join(LEGENDS)}")
    figures = {
        "trajectory": plot_trajectory(run, size=size, dpi=dpi, title=title),
        "errors": plot_errors(run, size=size, dpi=dpi, title=title),
        "modes": plot_modes(run, size=size, dpi=dpi, title=title),
    }
    sensed = plot_sensed(run, size=size, dpi=dpi, title=title)
    if sensed is not None:
        figures["sensors"] = sensed
    if footprint_times:
        figures["footprint"] = plot_footprint(
            run, footprint_times, sensed=read_sensed(run.path), size=size, dpi=dpi
        )
    return {
        name: save_figure(place_legend(fig, legend), out, name, fmts)
        for name, fig in figures.items()
    }
