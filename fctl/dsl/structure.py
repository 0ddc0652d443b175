"""The shape of a mission that checks and the compiler both need: its modes and transitions.

Phases become modes named ``phase1``, ``phase2``, ... by their position among all phases of
the file, unless named (``phase cruise: ...``). ``then`` after ``until GUARD`` becomes an edge
with that guard; after ``for T`` an edge on ``in mode for T``. The last phase of a chain with
no exit and no explicit transition out is where the chain ends: it counts as final. The first mode of the file is the initial
one. Edges keep file order, which breaks ties between equal priorities.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise
from typing import TypeVar

from fctl.dsl import ast
from fctl.errors import Span

S = TypeVar("S", bound=ast.Node)


@dataclass(frozen=True)
class ModeDecl:
    """One mode of the automaton, from a phase or a ``mode`` statement."""

    name: str
    body: ast.Body
    dwell: ast.Quantity | None
    final: bool  # written `final`, or the open end of a chain
    node: ast.Phase | ast.ModeStmt
    span: Span


@dataclass(frozen=True)
class EdgeDecl:
    """One transition; ``node`` is the phase exit or the edge statement it came from."""

    source: str
    target: str
    guard: ast.Guard
    priority: ast.Quantity | None
    node: ast.Node
    span: Span


def modes_of(mission: ast.Mission) -> tuple[ModeDecl, ...]:
    """Every mode in file order (duplicates included: the checks report them)."""
    modes: list[ModeDecl] = []
    position = 0
    # A chain's open end is final unless an explicit transition leaves it.
    sources = {s.source.text for s in mission.statements if isinstance(s, ast.EdgeStmt)}
    for stmt in mission.statements:
        if isinstance(stmt, ast.Chain):
            last = len(stmt.phases) - 1
            for i, phase in enumerate(stmt.phases):
                position += 1
                name = phase.name if phase.name is not None else f"phase{position}"
                open_end = i == last and phase.exit is None and name not in sources
                modes.append(
                    ModeDecl(
                        name, phase.body, phase.dwell, phase.final or open_end, phase, phase.span
                    )
                )
        elif isinstance(stmt, ast.ModeStmt):
            modes.append(ModeDecl(stmt.name, stmt.body, stmt.dwell, stmt.final, stmt, stmt.span))
    return tuple(modes)


def phase_names(chain: ast.Chain, mission: ast.Mission) -> list[str]:
    """The mode names of one chain's phases."""
    names = {id(m.node): m.name for m in modes_of(mission)}
    return [names[id(p)] for p in chain.phases]


def edges_of(mission: ast.Mission) -> tuple[EdgeDecl, ...]:
    """Every transition in file order; a phase exit with no next phase makes none."""
    edges: list[EdgeDecl] = []
    names = {id(m.node): m.name for m in modes_of(mission)}
    for stmt in mission.statements:
        if isinstance(stmt, ast.Chain):
            for phase, nxt in pairwise(stmt.phases):
                exit_ = phase.exit
                if isinstance(exit_, ast.Until):
                    guard: ast.Guard = exit_.guard
                elif isinstance(exit_, ast.For):
                    guard = ast.Event("in_mode", value=exit_.duration, span=exit_.span)
                else:
                    # No exit: `then` follows a phase that never ends (checked).
                    continue
                edges.append(
                    EdgeDecl(names[id(phase)], names[id(nxt)], guard, None, exit_, exit_.span)
                )
        elif isinstance(stmt, ast.EdgeStmt):
            edges.append(
                EdgeDecl(
                    stmt.source.text, stmt.target.text, stmt.guard, stmt.priority, stmt, stmt.span
                )
            )
    return tuple(edges)


def section_params(mission: ast.Mission, section: str) -> list[ast.Param]:
    """The parameters of every ``section`` statement, in file order."""
    out: list[ast.Param] = []
    for stmt in mission.statements:
        if isinstance(stmt, ast.SectionStmt) and stmt.section == section:
            out.extend(stmt.params)
    return out


def sensor_instances(mission: ast.Mission) -> dict[str, ast.SensorStmt]:
    """The mission's sensor instances by name, in file order: the first statement of each name
    whose kind is registered (a second one, or an unknown kind, is reported by the checks)."""
    out: dict[str, ast.SensorStmt] = {}
    for stmt in all_of(mission, ast.SensorStmt):
        if fits_instance(stmt):
            out.setdefault(stmt.name.text, stmt)
    return out


def fits_instance(stmt: ast.SensorStmt) -> bool:
    """Whether the statement fits an instance of a registered kind: not of the neighbour
    sensor (the engine's own only), nor the short form ``sensor obstacle`` of the engine's
    own sensors, which their sections set (``sensor front = obstacle`` is an instance)."""
    from fctl.registry.sensors import RESERVED, all_sensors

    kind = all_sensors().get(stmt.kind.text)
    return kind is not None and kind.fittable and not (kind.name in RESERVED and stmt.name.text == kind.name)


def sensor_field_dims(mission: ast.Mission) -> dict[str, str]:
    """The dimension of every field of the mission's sensor instances, by qualified name
    (``gps.x``: ``length``): what an event reading a field (``reading gps.x < 2m``) takes."""
    from fctl.registry.sensors import get_sensor

    return {
        f"{name}.{field}": f.dim
        for name, stmt in sensor_instances(mission).items()
        for field, f in get_sensor(stmt.kind.text).fields.items()
    }


def setting(mission: ast.Mission, name: str) -> ast.Setting | None:
    """The first one-value statement called ``name`` (duplicates are checked)."""
    for stmt in mission.statements:
        if isinstance(stmt, ast.Setting) and stmt.name == name:
            return stmt
    return None


def first(mission: ast.Mission, cls: type[S]) -> S | None:
    """The first statement of a kind, or None."""
    return next((s for s in mission.statements if isinstance(s, cls)), None)


def all_of(mission: ast.Mission, cls: type[S]) -> list[S]:
    """Every statement of a kind, in file order."""
    return [s for s in mission.statements if isinstance(s, cls)]


def terms_of(body: ast.Body) -> tuple[ast.Term, ...]:
    return (body,) if isinstance(body, ast.Term) else body.terms


def events_in(guard: ast.Guard) -> list[ast.Event]:
    """Every event of a guard, depth first."""
    if isinstance(guard, ast.Event):
        return [guard]
    if isinstance(guard, ast.NotG):
        return events_in(guard.part)
    out: list[ast.Event] = []
    for part in guard.parts:
        out.extend(events_in(part))
    return out


def leader_schedule(mission: ast.Mission) -> list[tuple[float, float, float, ast.Node]]:
    """The leader's (t, v, omega, statement) segments: its settings, then each ``leader at``.

    A ``leader at`` sets only what it names; the rest carries over from the segment before. A
    segment at 0 s replaces the settings. Call on a checked mission.
    """
    from fctl.dsl.schema import DEFAULT_LEADER, LEADER_SPECS
    from fctl.dsl.values import convert, number, real

    def apply(v: float, omega: float, params: tuple[ast.Param, ...]) -> tuple[float, float]:
        for p in params:
            value = real(convert(p.value, LEADER_SPECS[p.name]))
            v, omega = (value, omega) if p.name == "v" else (v, value)
        return v, omega

    v, omega = DEFAULT_LEADER
    sets = all_of(mission, ast.LeaderSet)
    for given in sets:
        v, omega = apply(v, omega, given.params)
    segments: list[tuple[float, float, float, ast.Node]] = [
        (0.0, v, omega, sets[0] if sets else mission)
    ]
    timed = sorted(all_of(mission, ast.LeaderAt), key=lambda s: number(s.time, "time"))
    for stmt in timed:
        t = number(stmt.time, "time")
        v, omega = apply(segments[-1][1], segments[-1][2], stmt.params)
        if t == 0.0:
            segments[0] = (0.0, v, omega, stmt)
        else:
            segments.append((t, v, omega, stmt))
    return segments
