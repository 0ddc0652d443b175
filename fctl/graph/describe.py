"""What a drawing of a hybrid automaton says: labels, the statistics of a run, the DOT text.

Modes are nodes labelled with their behaviour terms; edges carry their guards in the same
words events.jsonl uses (``describe_guard``). The initial mode has an entry arrow from a dot,
final modes are double circles, and node fill colours are the modes' colours in every run
figure (``fctl.plot.style.mode_colours``). ``stats`` (from ``stats_from_run``) overlays how
often each mode was entered, each edge traversed, and how long robots spent in each mode.
Drawing that graph and writing its files is ``fctl.graph.draw``'s job.

Typical use::

    dot_text = to_dot(automaton, stats=stats_from_run("runs/fig7"))
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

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
from fctl.plot.style import mode_colours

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


def stats_line(name: str, stats: ModeStats) -> str:
    """A mode's line of run statistics: entries and time spent."""
    seconds = stats.time.get(name, 0.0)
    share = 100.0 * seconds / stats.total_time if stats.total_time > 0 else 0.0
    return f"{stats.entries.get(name, 0)} entries, {seconds:.1f} robot-s ({share:.0f}%)"


def wrap_label(text: str) -> list[str]:
    """``text`` wrapped at ``LABEL_WIDTH`` for an edge label."""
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
            lines.append(stats_line(mode.name, stats))
        shape = "doublecircle" if mode.final else "circle"
        out.append(
            f'  "{_dot_string(mode.name)}" [shape={shape}, fillcolor="{colours[mode.name]}", '
            f"label={_dot_label(lines)}];"
        )
    for edge in automaton.edges:
        lines = wrap_label(describe_edge(edge))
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
