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
from fctl.errors import ParameterError
from fctl.plot.style import mode_colours

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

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


# Values as the mission wrote them, keyed by (mode, term index, parameter): ``beta0`` written
# ``80deg -> 0deg over 20s`` is drawn so, not as radians. Blend weights use term index -1.
Written = Mapping[tuple[str, int, str], str]
# The key under which ``written_values`` records that the mission writes angles in degrees:
# an angle it left at its default is then shown in degrees too (90deg, not 1.57).
ANGLE_UNIT = ("", -2, "angle unit")
ANGLE_PARAMS = ("beta0",)


def written_values(mission: object) -> dict[tuple[str, int, str], str]:
    """Every behaviour and blend parameter of a parsed mission (``fctl.dsl.ast.Mission``), as
    written, for ``to_dot``/``draw`` to show values in the mission's own units."""
    from fctl.dsl import ast
    from fctl.dsl.format import format_number
    from fctl.dsl.structure import modes_of, terms_of

    def text(v: object) -> str | None:
        if isinstance(v, ast.Quantity):
            return format_number(v.magnitude) + v.unit
        if isinstance(v, ast.RampValue):
            parts = (text(v.start), text(v.end), text(v.over))
            return None if None in parts else f"{parts[0]}->{parts[1]} over {parts[2]}"
        return None

    out: dict[tuple[str, int, str], str] = {}
    for decl in modes_of(mission):  # type: ignore[arg-type]
        for index, term in enumerate(terms_of(decl.body)):
            for param in term.params:
                shown = text(param.value)
                if shown is not None:
                    out[(decl.name, index, param.name)] = shown
                if isinstance(param.value, ast.Quantity) and param.value.unit == "deg":
                    out[ANGLE_UNIT] = "deg"
                if isinstance(param.value, ast.RampValue) and param.value.start.unit == "deg":
                    out[ANGLE_UNIT] = "deg"
        if isinstance(decl.body, ast.Blend):
            for param in decl.body.params:
                shown = text(param.value)
                if shown is not None:
                    out[(decl.name, -1, param.name)] = shown
    return out


def format_value(value: Value) -> str:
    """``0.8`` or, for a ramp, ``0.8->1.2 over 5s`` (the mission language's ramp syntax)."""
    if isinstance(value, Ramp):
        return f"{_num(value.start)}->{_num(value.end)} over {_num(value.duration)}s"
    return _num(float(value))


def describe_term(
    term: Term, written: Mapping[str, str] | None = None, angle_unit: str = ""
) -> str:
    """``serial d0=0.8 beta0=0 k=1`` with only the informative parameters.

    ``written``: parameter -> the text the mission wrote; such parameters are always shown,
    in the mission's units. ``angle_unit="deg"`` shows other angles in degrees.
    """
    from fctl.registry.laws import all_laws

    law = all_laws().get(term.behaviour)
    defaults = law.defaults if law is not None else {}
    written = written or {}
    shown = []
    for key, value in term.params:
        if key in written:
            shown.append(f"{key}={written[key]}")
        elif key in ANGLE_PARAMS and angle_unit == "deg" and not isinstance(value, Ramp):
            shown.append(f"{key}={_num(math.degrees(float(value)))}deg")
        elif (
            key in ALWAYS_SHOWN
            or isinstance(value, Ramp)
            or not math.isclose(
                float(value), defaults.get(key, math.nan), rel_tol=1e-9, abs_tol=1e-12
            )
        ):
            shown.append(f"{key}={format_value(value)}")
    return " ".join([term.behaviour, *shown])


def _of(written: Written | None, mode: str, index: int) -> dict[str, str]:
    if not written:
        return {}
    return {k[2]: v for k, v in written.items() if k[0] == mode and k[1] == index}


def describe_mode(mode: Mode, written: Written | None = None) -> list[str]:
    """Lines summarising a mode: one per term, the blend weights when they matter, the dwell."""
    unit = (written or {}).get(ANGLE_UNIT, "")
    lines = [
        describe_term(t, _of(written, mode.name, i), unit) for i, t in enumerate(mode.terms)
    ]
    if len(mode.terms) > 1:
        blend = _of(written, mode.name, -1)
        a = blend.get("alpha_s", format_value(mode.alpha_s))
        b = blend.get("beta_a", format_value(mode.beta_a))
        lines.append(f"alpha_s={a} beta_a={b}")
    if mode.min_dwell > 0:
        lines.append(f"dwell {_num(mode.min_dwell)}s")
    return lines


def describe_edge(edge: Edge) -> str:
    """The guard as text without its outermost parentheses, said once.

    A compiled mission labels each edge with its guard as written (``obstacle within 60cm``,
    ``for 25s``): that text is the guard in the mission's own units and is shown alone. A
    label that is a bare name (``finish``) names the guard: ``finish: time >= 30s``.
    """
    text = describe_guard(edge.guard)
    if text.startswith("(") and text.endswith(")") and _balanced(text[1:-1]):
        text = text[1:-1]
    if edge.label and edge.label != text:
        text = f"{edge.label}: {text}" if edge.label.isidentifier() else edge.label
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


def to_dot(
    automaton: HybridAutomaton, stats: ModeStats | None = None, written: Written | None = None
) -> str:
    """The automaton as a Graphviz digraph (left to right); ``written`` from ``written_values``."""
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
        lines = [mode.name, *describe_mode(mode, written)]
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
            lines = [w for line in describe_mode(mode, written) for w in _wrap(line)]
            if stats:
                lines.append(_stats_line(mode.name, stats))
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


def stats_from_run(run_dir: str | Path) -> ModeStats:
    """Mode entries and edge traversals from events.jsonl, time per mode from trajectory.csv.

    The interval between two logged ticks counts for the mode active at the first of them.
    Each robot's entry into the mode it starts in counts once: the mode it left by its first
    transition, or its mode at the first logged tick when it never switched. (The first
    logged row is written after the tick's transitions, so a switch at t = 0 hides the
    starting mode from the trajectory.)
    """
    from fctl.results import load_run

    run = load_run(run_dir)
    transitions = run.transitions()
    first_from: dict[int, str] = {}
    for e in transitions:
        first_from.setdefault(int(e.get("robot", 0)), str(e.get("from")))
    entries: dict[str, int] = {}
    for column, rid in enumerate(run.robots):
        code = run.mode[0, column]
        name = first_from.get(int(rid)) or (run.mode_names[code] if code >= 0 else None)
        if name is not None:
            entries[name] = entries.get(name, 0) + 1
    edges: dict[tuple[str, str], int] = {}
    for e in transitions:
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
