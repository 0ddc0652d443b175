"""Gallery thumbnails of a run: its trajectory and error figures, small and cheap to draw.

A thumbnail is the full figure (``plot_trajectory``, ``plot_errors``: the same paths, mode
bands, poses, switches and zero lines) stripped of everything the gallery's 160-pixel cell
cannot show anyway: the legend, titles, axis labels and ticks. Without text there is no layout
to solve: the axes are placed by hand and the figure is drawn once, where the full figure's
constrained layout measures every label and draws twice. What that saves over a sweep:
bench/README.md, "Per-run plots in a batch" (``bench/batch_plots.py``).

The full-size figures stay one command away: ``fctl plot RUN_DIR`` draws them from the data.

Typical use::

    draw_thumbnails("runs/sweep/fig5/k=0.5__seed=0")   # {"trajectory": .../trajectory.thumb.png, ...}
"""

from __future__ import annotations

import io
from collections.abc import Iterable
from pathlib import Path

from matplotlib.figure import Figure

from fctl.errors import FctlError
from fctl.plot.errors import plot_errors
from fctl.plot.figure import save_figure
from fctl.plot.kinds import GALLERY_FIGURES, thumbnail_name
from fctl.plot.trajectory import plot_trajectory
from fctl.results import load_run

# 320 x 240 pixels: the gallery shows 160 CSS pixels wide, so a 2x (HiDPI) screen still gets
# one image pixel per screen pixel; 4:3 like the full figures.
THUMB_SIZE: tuple[float, float] = (3.2, 2.4)
THUMB_DPI = 100
# Figure fractions: a hairline margin so the spines are not cut, a gap between stacked panels.
_MARGIN = 0.02
_GAP = 0.02


def as_thumbnail(fig: Figure) -> Figure:
    """Strip ``fig`` to its data in place (no legend, titles, labels, ticks; no layout engine),
    its axes stacked by hand over the whole canvas; returns ``fig``."""
    fig.set_layout_engine(None)  # None, not "none": a placeholder engine still draws twice
    for legend in list(fig.legends):
        legend.remove()
    axes = fig.axes
    height = (1.0 - 2 * _MARGIN - _GAP * (len(axes) - 1)) / max(len(axes), 1)
    for i, ax in enumerate(axes):
        ax.set_title("")
        ax.set_xlabel("")
        ax.set_ylabel("")
        # No ticks, so no tick labels to lay out and no grid lines to place: a grid without
        # numbers says nothing at this size.
        ax.set_xticks([])
        ax.set_yticks([])
        top = 1.0 - _MARGIN - i * (height + _GAP)
        ax.set_position((_MARGIN, top - height, 1.0 - 2 * _MARGIN, height))
    return fig


def thumbnail_figures(run_dir: str | Path) -> dict[str, Figure]:
    """The gallery's figures of a run as thumbnails (Figures, for tests to inspect)."""
    run = load_run(run_dir)
    makers = {"trajectory": plot_trajectory, "errors": plot_errors}
    return {
        name: as_thumbnail(makers[name](run, size=THUMB_SIZE, dpi=THUMB_DPI, title=""))
        for name in GALLERY_FIGURES
    }


def draw_thumbnails(run_dir: str | Path, out_dir: str | Path | None = None) -> dict[str, Path]:
    """Write ``<figure>.thumb.png`` for each gallery figure into ``out_dir`` (default: the run
    directory); returns {figure name: path}."""
    out = Path(out_dir) if out_dir is not None else Path(run_dir)
    written = {}
    for name, fig in thumbnail_figures(run_dir).items():
        stem = thumbnail_name(name).removesuffix(".png")
        written[name] = save_figure(fig, out, stem, ("png",))[0]
    return written


def has_gallery_figures(run_dir: str | Path) -> bool:
    """Whether the gallery has an image of each of its figures for this run: the thumbnail
    or the full-size PNG."""
    d = Path(run_dir)
    return all(
        (d / thumbnail_name(n)).is_file() or (d / f"{n}.png").is_file() for n in GALLERY_FIGURES
    )


def fill_thumbnails(run_dirs: Iterable[str | Path]) -> list[Path]:
    """Draw the thumbnails of each run that lacks a gallery figure (a run reused from a batch
    made with ``--plots none``); returns the runs drawn. A run whose data cannot be drawn is
    left as it is: its gallery cells stay empty, its row stays."""
    drawn = []
    for run_dir in run_dirs:
        if has_gallery_figures(run_dir):
            continue
        try:
            draw_thumbnails(run_dir)
        except (FctlError, OSError):
            continue
        drawn.append(Path(run_dir))
    return drawn


def warm_up() -> None:
    """Draw one small figure in memory, so that matplotlib's first-draw costs (caches of
    paths, colours, the Agg renderer) are paid once by a fork server, not by every run."""
    fig = Figure(figsize=THUMB_SIZE, dpi=THUMB_DPI)
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0], [0.0, 1.0])
    ax.set_title("warm-up")
    fig.savefig(io.BytesIO(), format="png")
