"""Drawing a hybrid automaton and writing it: DOT files, and SVG/PNG/PDF images.

``draw`` writes the DOT text of ``fctl.graph.describe.to_dot`` and, for an image, runs Graphviz
``dot`` when it is on PATH; otherwise a layered layout (columns by distance from the initial
mode) is drawn with matplotlib, imported only then (``draw_matplotlib``).

Typical use::

    draw(automaton, "fig7.svg", stats=stats_from_run("runs/fig7"))   # fig7.dot + fig7.svg
"""

from __future__ import annotations

import logging
import math
import shutil
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fctl.automaton.model import HybridAutomaton
from fctl.errors import ParameterError
from fctl.graph.describe import (
    ModeStats,
    Written,
    describe_edge,
    describe_mode,
    stats_line,
    to_dot,
    wrap_label,
)
from fctl.plot.style import mode_colours

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

log = logging.getLogger(__name__)

IMAGE_FORMATS = ("svg", "png", "pdf")


def layers(automaton: HybridAutomaton) -> list[list[str]]:
    """Modes grouped by breadth-first distance from the initial mode; unreachable modes last."""
    depth = {automaton.initial: 0}
    frontier = [automaton.initial]
    while frontier:
        nxt = []
        for name in frontier:
            for edge in automaton.edges_from(name):
                if edge.target not in depth:
                    depth[edge.target] = depth[name] + 1
                    nxt.append(edge.target)
        frontier = nxt
    last = max(depth.values()) + 1
    groups: dict[int, list[str]] = {}
    for mode in automaton.modes:
        groups.setdefault(depth.get(mode.name, last), []).append(mode.name)
    return [groups[k] for k in sorted(groups)]


def _xy(point: np.ndarray) -> tuple[float, float]:
    return float(point[0]), float(point[1])


def _overlaps(box: Bbox, others: list[Bbox], pad: float) -> bool:
    return any(box.expanded(1.0, 1.0).padded(pad).overlaps(o) for o in others)


def _separate(ax: Axes, fixed: list[Text], movable: list[tuple[Text, np.ndarray]]) -> None:
    """Move each edge label along its own direction until its box touches no other text.

    Mode names and mode descriptions stay put; edge labels are placed one by one, stepping
    away from their edge (then towards the other side) until clear of every text already
    placed. The axes limits are fixed beforehand, so display boxes do not change afterwards.
    """
    fig = ax.figure
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    placed = [t.get_window_extent(renderer) for t in fixed]
    step = 0.12  # data units (node spacing is 3-4): small enough to stay near the edge
    for text, normal in movable:
        start = np.array(text.get_position(), dtype=float)
        best = start
        for k in range(1, 120):
            box = text.get_window_extent(renderer)
            if not _overlaps(box, placed, 2.0):
                break
            # 0, +1, -1, +2, -2, ... steps along the normal.
            offset = ((k + 1) // 2) * (1 if k % 2 else -1) * step
            best = start + offset * normal
            text.set_position((float(best[0]), float(best[1])))
        placed.append(text.get_window_extent(renderer))


def draw_matplotlib(
    automaton: HybridAutomaton, stats: ModeStats | None = None, written: Written | None = None
) -> Figure:
    """The automaton drawn without Graphviz: columns by depth, curved labelled arrows.

    Edge labels are moved clear of every mode label and of each other (``_separate``).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, FancyArrowPatch

    from fctl.plot.figure import house_style

    radius, dx, dy = 0.6, 5.2, 4.2
    columns = layers(automaton)
    pos: dict[str, np.ndarray] = {}
    for c, names in enumerate(columns):
        for r, name in enumerate(names):
            pos[name] = np.array([c * dx, -(r - (len(names) - 1) / 2.0) * dy])
    colours = mode_colours(m.name for m in automaton.modes)
    # About 0.65 in per data unit: 6 pt text of LABEL_WIDTH characters fits between columns.
    xs = np.array([p[0] for p in pos.values()])
    ys = np.array([p[1] for p in pos.values()])
    x0, x1 = xs.min() - 3.0, xs.max() + 3.0
    y0, y1 = ys.min() - 3.4, ys.max() + 2.6
    scale = 0.65
    with house_style():
        fig = Figure(figsize=((x1 - x0) * scale, (y1 - y0) * scale), dpi=150)
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_axis_off()
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        fixed: list[Text] = []
        movable: list[tuple[Text, np.ndarray]] = []
        for mode in automaton.modes:
            p = pos[mode.name]
            ax.add_patch(
                Circle(
                    _xy(p),
                    radius,
                    facecolor=colours[mode.name],
                    edgecolor="black",
                    lw=0.8,
                    zorder=3,
                )
            )
            if mode.final:
                ax.add_patch(
                    Circle(_xy(p), radius * 0.85, fill=False, edgecolor="black", lw=0.8, zorder=4)
                )
            fixed.append(
                ax.text(
                    p[0], p[1], mode.name, ha="center", va="center", fontsize=8, weight="bold",
                    zorder=5,
                )
            )
            lines = [w for line in describe_mode(mode, written) for w in wrap_label(line)]
            if stats:
                lines.append(stats_line(mode.name, stats))
            fixed.append(
                ax.text(
                    p[0],
                    p[1] - radius - 0.1,
                    "\n".join(lines),
                    ha="center",
                    va="top",
                    fontsize=6,
                    zorder=5,
                )
            )
        start = pos[automaton.initial]
        ax.add_patch(
            FancyArrowPatch(
                _xy(start - [1.4 * radius + 0.5, 0]),
                _xy(start - [radius, 0]),
                arrowstyle="-|>",
                mutation_scale=10,
                zorder=2,
            )
        )
        ax.plot(*(start - [1.4 * radius + 0.5, 0]), "o", color="black", markersize=3)
        for edge in automaton.edges:
            a, b = pos[edge.source], pos[edge.target]
            text = "\n".join(wrap_label(describe_edge(edge)))
            if stats is not None:
                text += f"\nx{stats.edges.get((edge.source, edge.target), 0)}"
            if edge.source == edge.target:
                # A self-loop leaves the node top-left and comes back top-right.
                p0 = a + radius * np.array([math.cos(2.2), math.sin(2.2)])
                p1 = a + radius * np.array([math.cos(0.94), math.sin(0.94)])
                rad, anchor, normal = -1.6, a + [0.0, radius + 0.55], np.array([0.0, 1.0])
            else:
                u = (b - a) / np.linalg.norm(b - a)
                p0, p1 = a + radius * u, b - radius * u
                rad = 0.25
                d = p1 - p0
                # matplotlib's arc3 bulges along (dy, -dx) by rad * |d| / 2 at its apex; the
                # label sits just outside the apex, so two opposite edges label both sides.
                normal = np.array([d[1], -d[0]]) / np.linalg.norm(d)
                anchor = (p0 + p1) / 2.0 + (rad * np.linalg.norm(d) / 2.0 + 0.08) * normal
            if abs(normal[1]) >= abs(normal[0]):
                ha, va = "center", ("bottom" if normal[1] > 0 else "top")
            else:
                ha, va = ("left" if normal[0] > 0 else "right"), "center"
            ax.add_patch(
                FancyArrowPatch(
                    _xy(p0),
                    _xy(p1),
                    connectionstyle=f"arc3,rad={rad}",
                    arrowstyle="-|>",
                    mutation_scale=10,
                    lw=0.8,
                    zorder=2,
                )
            )
            label = ax.text(
                anchor[0],
                anchor[1],
                text,
                ha=ha,
                va=va,
                fontsize=6,
                zorder=6,
                bbox={
                    "boxstyle": "round,pad=0.1",
                    "facecolor": "white",
                    "edgecolor": "none",
                    "alpha": 0.7,
                },
            )
            movable.append((label, normal))
        _separate(ax, fixed, movable)
    return fig


def draw(
    automaton: HybridAutomaton,
    path: str | Path,
    stats: ModeStats | None = None,
    written: Written | None = None,
) -> list[Path]:
    """Write ``<path>.dot`` always, and the image ``path`` when it ends in .svg, .png or .pdf.

    Returns the paths written. The image comes from Graphviz ``dot`` when installed, else from
    ``draw_matplotlib`` (also when ``dot`` fails, with a logged warning).
    """
    target = Path(path)
    fmt = target.suffix.lower().lstrip(".")
    if fmt not in ("dot", "gv", *IMAGE_FORMATS):
        raise ParameterError(
            "output", f"unsupported image type '{target.suffix}'; use .dot, .svg, .png or .pdf"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    dot_path = target if fmt in ("dot", "gv") else target.with_suffix(".dot")
    dot_path.write_text(to_dot(automaton, stats, written), encoding="utf-8")
    out = [dot_path]
    if fmt in ("dot", "gv"):
        return out
    dot = shutil.which("dot")
    if dot is not None:
        result = subprocess.run(
            [dot, f"-T{fmt}", str(dot_path), "-o", str(target)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        if result.returncode == 0:
            return [*out, target]
        log.warning(
            "graphviz dot failed (%s); drawing with matplotlib instead", result.stderr.strip()
        )
    fig = draw_matplotlib(automaton, stats, written)
    from fctl.plot.figure import house_style

    with house_style():
        fig.savefig(target, format=fmt, dpi=fig.dpi)
    return [*out, target]
