"""Drawing a hybrid automaton: Graphviz DOT text, and SVG/PNG/PDF images.

Modes are nodes labelled with their behaviour terms; edges carry their guards in the same
words events.jsonl uses (``describe_guard``). The initial mode has an entry arrow from a dot,
final modes are double circles, and node fill colours are the modes' colours in every run
figure (``fctl.plot.style.mode_colours``). ``stats`` (from ``stats_from_run``) overlays how
often each mode was entered, each edge traversed, and how long robots spent in each mode.

Images go through Graphviz ``dot`` when it is on PATH; otherwise a layered layout (columns by
distance from the initial mode) is drawn with matplotlib, imported only then.

Typical use::

    draw(automaton, "fig7.svg", stats=stats_from_run("runs/fig7"))   # fig7.dot + fig7.svg
"""

from __future__ import annotations

import logging
import math
import shutil
import subprocess
import sys
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fctl.automaton.model import (
    Edge,
    HybridAutomaton,
    Mode,
    Ramp,
    Term,
    Value,
    describe_guard,
)
from fctl.errors import FctlError, ParameterError
from fctl.plot.style import mode_colours

if TYPE_CHECKING:
    from matplotlib.figure import Figure

log = logging.getLogger(__name__)

IMAGE_FORMATS = ("svg", "png", "pdf")
# Guards longer than this wrap onto several lines, so labels stay near their edge.
LABEL_WIDTH = 32
# Parameters always shown for a term (the formation geometry); others only when they differ
# from the law's registered defaults, to keep nodes legible.
ALWAYS_SHOWN = ("d0", "beta0")


@dataclass(frozen=True)
class ModeStats:
    """What a run did with its automaton, summed over robots.

    entries: times each mode was entered, counting the robots that start in it;
    edges: traversals per (source, target); time: robot-seconds spent in each mode.
    """

    entries: Mapping[str, int]
    edges: Mapping[tuple[str, str], int]
    time: Mapping[str, float]

    @property
    def total_time(self) -> float:
        return float(sum(self.time.values()))


def _num(x: float) -> str:
    return f"{x:.3g}"


def format_value(value: Value) -> str:
    """``0.8`` or, for a ramp, ``0.8->1.2 over 5s`` (the mission language's ramp syntax)."""
    if isinstance(value, Ramp):
        return f"{_num(value.start)}->{_num(value.end)} over {_num(value.duration)}s"
    return _num(float(value))


def describe_term(term: Term) -> str:
    """``serial d0=0.8 beta0=0 k=1`` with only the informative parameters."""
    from fctl.registry.laws import all_laws

    law = all_laws().get(term.behaviour)
    defaults = law.defaults if law is not None else {}
    shown = []
    for key, value in term.params:
        if (
            key in ALWAYS_SHOWN
            or isinstance(value, Ramp)
            or not math.isclose(
                float(value), defaults.get(key, math.nan), rel_tol=1e-9, abs_tol=1e-12
            )
        ):
            shown.append(f"{key}={format_value(value)}")
    return " ".join([term.behaviour, *shown])


def describe_mode(mode: Mode) -> list[str]:
    """Lines summarising a mode: one per term, the blend weights when they matter, the dwell."""
    lines = [describe_term(t) for t in mode.terms]
    if len(mode.terms) > 1:
        lines.append(f"alpha_s={format_value(mode.alpha_s)} beta_a={format_value(mode.beta_a)}")
    if mode.min_dwell > 0:
        lines.append(f"dwell {_num(mode.min_dwell)}s")
    return lines


def describe_edge(edge: Edge) -> str:
    """The guard as text without its outermost parentheses, with the edge's name if any."""
    text = describe_guard(edge.guard)
    if text.startswith("(") and text.endswith(")") and _balanced(text[1:-1]):
        text = text[1:-1]
    if edge.label:
        text = f"{edge.label}: {text}"
    if edge.priority:
        text += f" [priority {edge.priority}]"
    return text


def _balanced(text: str) -> bool:
    depth = 0
    for ch in text:
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth < 0:
            return False
    return depth == 0


def _stats_line(name: str, stats: ModeStats) -> str:
    seconds = stats.time.get(name, 0.0)
    share = 100.0 * seconds / stats.total_time if stats.total_time > 0 else 0.0
    return f"{stats.entries.get(name, 0)} entries, {seconds:.1f} robot-s ({share:.0f}%)"


def _wrap(text: str) -> list[str]:
    return textwrap.wrap(text, LABEL_WIDTH, break_long_words=False) or [""]


def _dot_string(text: str) -> str:
    # DOT quoted strings: escape backslashes and quotes; lines are joined with the \n escape.
    return text.replace("\\", "\\\\").replace('"', '\\"')


def _dot_label(lines: list[str]) -> str:
    return '"' + "\\n".join(_dot_string(line) for line in lines) + '"'


def to_dot(automaton: HybridAutomaton, stats: ModeStats | None = None) -> str:
    """The automaton as a Graphviz digraph (left to right)."""
    colours = mode_colours(m.name for m in automaton.modes)
    out = [
        "digraph automaton {",
        "  rankdir=LR;",
        '  node [shape=circle, style=filled, fontname="Helvetica", fontsize=10];',
        '  edge [fontname="Helvetica", fontsize=9];',
        '  __start [shape=point, width=0.12, label=""];',
        f'  __start -> "{_dot_string(automaton.initial)}";',
    ]
    for mode in automaton.modes:
        lines = [mode.name, *describe_mode(mode)]
        if stats is not None:
            lines.append(_stats_line(mode.name, stats))
        shape = "doublecircle" if mode.final else "circle"
        out.append(
            f'  "{_dot_string(mode.name)}" [shape={shape}, fillcolor="{colours[mode.name]}", '
            f"label={_dot_label(lines)}];"
        )
    for edge in automaton.edges:
        lines = _wrap(describe_edge(edge))
        width = ""
        if stats is not None:
            count = stats.edges.get((edge.source, edge.target), 0)
            lines.append(f"x{count}")
            # Pen width grows with the log of the traversals, so busy edges stand out.
            width = f", penwidth={1.0 + math.log1p(count):.2f}"
        out.append(
            f'  "{_dot_string(edge.source)}" -> "{_dot_string(edge.target)}" '
            f"[label={_dot_label(lines)}{width}];"
        )
    out.append("}")
    return "\n".join(out) + "\n"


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


def draw_matplotlib(automaton: HybridAutomaton, stats: ModeStats | None = None) -> Figure:
    """The automaton drawn without Graphviz: columns by depth, curved labelled arrows."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, FancyArrowPatch

    from fctl.plot.artists import frame_equal
    from fctl.plot.figure import house_style

    radius, dx, dy = 0.6, 4.2, 3.4
    columns = layers(automaton)
    pos: dict[str, np.ndarray] = {}
    for c, names in enumerate(columns):
        for r, name in enumerate(names):
            pos[name] = np.array([c * dx, -(r - (len(names) - 1) / 2.0) * dy])
    colours = mode_colours(m.name for m in automaton.modes)
    width = max(len(columns) * 2.6, 4.0)
    height = max(max(len(c) for c in columns) * 2.2, 3.0)
    with house_style():
        fig = Figure(figsize=(width, height), dpi=150, layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        ax.set_axis_off()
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
            ax.text(
                p[0], p[1], mode.name, ha="center", va="center", fontsize=8, weight="bold", zorder=5
            )
            lines = describe_mode(mode) + ([_stats_line(mode.name, stats)] if stats else [])
            ax.text(
                p[0],
                p[1] - radius - 0.1,
                "\n".join(lines),
                ha="center",
                va="top",
                fontsize=6,
                zorder=5,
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
            text = "\n".join(_wrap(describe_edge(edge)))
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
            ax.text(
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
        xs = np.array([p[0] for p in pos.values()])
        ys = np.array([p[1] for p in pos.values()])
        frame_equal(ax, xs.min() - 2.2, xs.max() + 1.4, ys.min() - 1.8, ys.max() + 1.6)
    return fig


def draw(
    automaton: HybridAutomaton, path: str | Path, stats: ModeStats | None = None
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
    dot_path.write_text(to_dot(automaton, stats), encoding="utf-8")
    written = [dot_path]
    if fmt in ("dot", "gv"):
        return written
    dot = shutil.which("dot")
    if dot is not None:
        result = subprocess.run(
            [dot, f"-T{fmt}", str(dot_path), "-o", str(target)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        if result.returncode == 0:
            return [*written, target]
        log.warning(
            "graphviz dot failed (%s); drawing with matplotlib instead", result.stderr.strip()
        )
    fig = draw_matplotlib(automaton, stats)
    from fctl.plot.figure import house_style

    with house_style():
        fig.savefig(target, format=fmt, dpi=fig.dpi)
    return [*written, target]


def stats_from_run(run_dir: str | Path) -> ModeStats:
    """Mode entries and edge traversals from events.jsonl, time per mode from trajectory.csv.

    The interval between two logged ticks counts for the mode active at the first of them.
    """
    from fctl.plot.runio import load_run

    run = load_run(run_dir)
    entries: dict[str, int] = {}
    for code in run.mode[0]:
        if code >= 0:
            name = run.mode_names[code]
            entries[name] = entries.get(name, 0) + 1
    edges: dict[tuple[str, str], int] = {}
    for e in run.transitions():
        key = (str(e.get("from")), str(e.get("to")))
        edges[key] = edges.get(key, 0) + 1
        entries[key[1]] = entries.get(key[1], 0) + 1
    dt = np.diff(run.t)
    time: dict[str, float] = {}
    codes = run.mode[:-1]
    for c, name in enumerate(run.mode_names):
        seconds = float((dt[:, None] * (codes == c)).sum())
        if seconds > 0:
            time[name] = seconds
    return ModeStats(entries=entries, edges=edges, time=time)


def cli_graph(
    automaton: HybridAutomaton, output_path: str | Path, run_dir: str | Path | None = None
) -> int:
    """``fctl graph``: draw the automaton, with the run's statistics when ``run_dir`` is given.

    Prints the paths written; returns 0, or 2 with the error on stderr.
    """
    try:
        stats = stats_from_run(run_dir) if run_dir is not None else None
        written = draw(automaton, output_path, stats)
    except FctlError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for p in written:
        print(p)
    return 0
