"""``--set NAME=VALUE`` overrides and ``sweep`` statements, both applied to the syntax tree.

A bare ``NAME`` overrides every parameter called NAME anywhere in the mission, written or left
at its default: ``k`` sets the ``k`` of every serial term, ``range`` both sensors' range.
``SECTION.NAME`` narrows it to one place, where SECTION is a sensor or settings section
(``neighbour``, ``obstacle``, ``limits``, ``rates``, ``switching``), a registered sensor's
instance (``gps.noise`` for ``sensor gps = position``), ``leader``, ``team``, a
law (any registered one: ``serial``, ``avoid``, a user's ``pursuit``), ``blend``, or a mode name (``cruise``, ``phase2``); two
qualifiers narrow further (``cruise.serial.k``). ``duration``, ``seed``, ``dynamics``,
``hop_delay``, ``world`` and ``robot`` are overridden by their name. VALUE is written as in a
mission (``0.7``, ``80deg``, ``stop``, ``10s..12s``, ``"80deg -> 0deg over 20s"``).

Per-robot and per-link values are values of that name too: ``--set k=2`` replaces the ``k`` of
every mode and of every ``robot N: ... k=..`` statement, ``--set beta0=30deg`` every link's
``beta0`` as well, ``--set neighbour.range=2`` every robot's own neighbour range, ``--set
gps.noise=0.1`` every robot's own ``gps noise``. (A robot's own value is replaced where it is
written; none is added.)

Overrides are applied before the checks, so a bad value gets the same diagnostic as in the
file, pointing at the parameter it replaced and saying ``(from --set k=-1)``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields, replace
from decimal import Decimal, InvalidOperation
from itertools import product
from typing import Any, TypeVar

from fctl.dsl import ast
from fctl.dsl.diagnostics import suggest
from fctl.dsl.format import format_number, format_value
from fctl.dsl.schema import (
    BLEND_SPECS,
    LAYOUT_SPECS,
    LEADER_SPECS,
    SECTION_SPECS,
    SETTING_ALIASES,
    WAYPOINT_SPECS,
    law_specs,
    sensor_specs,
)
from fctl.dsl.structure import all_of, modes_of
from fctl.errors import FctlError, ParameterError, Span
from fctl.seeds import MAX_SEED, SEED_RULE

_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*){0,2}")
M = TypeVar("M", ast.Phase, ast.ModeStmt)
TOP_LEVEL = ("duration", "seed", "dynamics", "integration", "collisions", "simulator", "trajectory", "hop_delay", "world", "robot")
# A sweep wider than this is a typing mistake (0..1 step 0.0001), not an experiment.
MAX_SWEEP_VALUES = 1000
MAX_SWEEP_RUNS = 100_000


@dataclass(frozen=True)
class Sweep:
    """The runs of a batch: every combination of ``parameters``, each with every seed.

    ``parameters`` maps an override name to its values, as text ``--set`` accepts.
    """

    parameters: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    seeds: tuple[int, ...] = (0,)

    def combinations(self) -> Iterator[dict[str, str]]:
        """Each combination of parameter values, as overrides (one empty dict if none)."""
        names = list(self.parameters)
        for values in product(*(self.parameters[n] for n in names)):
            yield dict(zip(names, values, strict=True))

    def runs(self) -> Iterator[tuple[dict[str, str], int]]:
        """(overrides, seed) for every run of the batch."""
        for combo in self.combinations():
            for seed in self.seeds:
                yield combo, seed

    @property
    def size(self) -> int:
        n = len(self.seeds)
        for values in self.parameters.values():
            n *= len(values)
        return n


class SweepProblem(ValueError):
    def __init__(self, message: str, node: ast.Node, hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.node = node
        self.hint = hint


# ---- overrides ------------------------------------------------------------------------------


def apply_overrides(
    mission: ast.Mission, overrides: Mapping[str, str], origin: str = "--set"
) -> ast.Mission:
    """The mission with every override applied; ParameterError for an unknown name or bad text."""
    from fctl.dsl.parse import parse_value

    for key, text in overrides.items():
        if not _KEY.fullmatch(key):
            raise ParameterError(
                key, "is not a parameter name", hint="write NAME or SECTION.NAME, e.g. serial.k"
            )
        label = f"{origin} {key}={text}"
        try:
            value = parse_value(str(text), label)
        except FctlError as err:
            raise ParameterError(key, f"cannot read the value {text!r}: {_plain(err)}") from None
        mission = apply_value(mission, key, _with_origin(value, label))
    return mission


def apply_value(
    mission: ast.Mission, key: str, value: ast.Value, *, relocate: bool = True
) -> ast.Mission:
    """The mission with the parameter(s) named ``key`` set to ``value``.

    With ``relocate`` the value takes the span of the parameter it replaces (or of the place it
    is added to), so diagnostics point into the file; a sweep keeps its value's own span.
    """
    applier = _Applier(mission, key, value, relocate)
    new = applier.run()
    if not applier.hit:
        names = override_names(mission)
        hint = suggest(key, names) or suggest(key.rpartition(".")[2], names)
        raise ParameterError(key, "no parameter of that name in this mission", hint=hint)
    return new


def override_names(mission: ast.Mission) -> set[str]:
    """Every NAME and SECTION.NAME an override may use on this mission."""
    names: set[str] = set(TOP_LEVEL)
    for section, table in SECTION_SPECS.items():
        for p in table:
            names.update((p, f"{section}.{p}"))
    for stmt in all_of(mission, ast.SensorStmt):
        for p in sensor_specs(stmt.kind.text):
            names.update((p, f"{stmt.name.text}.{p}"))
    waypoints = any(isinstance(s, ast.LeaderWaypoints) for s in mission.statements)
    for p in WAYPOINT_SPECS if waypoints else LEADER_SPECS:
        names.update((p, f"leader.{p}"))
    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    names.add("team.count")
    if team is None or team.placement is None or isinstance(team.placement, ast.Layout):
        for p in LAYOUT_SPECS:
            names.update((p, f"team.{p}"))
    for mode in modes_of(mission):
        names.update(("dwell", f"{mode.name}.dwell"))
        terms = (mode.body,) if isinstance(mode.body, ast.Term) else mode.body.terms
        if isinstance(mode.body, ast.Blend):
            for p in BLEND_SPECS:
                names.update((p, f"blend.{p}", f"{mode.name}.{p}", f"{mode.name}.blend.{p}"))
        for term in terms:
            b = term.behaviour
            for p in law_specs(b):
                names.update((p, f"{b}.{p}", f"{mode.name}.{p}", f"{mode.name}.{b}.{p}"))
    return names


class _Applier:
    """One override over the whole tree; ``hit`` says whether anything took it."""

    def __init__(self, mission: ast.Mission, key: str, value: ast.Value, relocate: bool) -> None:
        self.mission = mission
        parts = key.split(".")
        self.leaf = parts[-1]
        self.quals = parts[:-1]
        self.value = value
        self.relocate = relocate
        self.hit = False

    def _match(self, labels: set[str]) -> bool:
        return len(set(self.quals)) == len(self.quals) and all(q in labels for q in self.quals)

    def _placed(self, span: Span) -> ast.Value:
        return _deep(self.value, span=span) if self.relocate else self.value

    def _quantity(self, span: Span) -> ast.Quantity:
        value = self._placed(span)
        assert isinstance(value, ast.Quantity)  # callers checked self.value first
        return value

    def _params(
        self, params: tuple[ast.Param, ...], where: Span, add: bool = True
    ) -> tuple[ast.Param, ...]:
        """``params`` with the leaf replaced, or added (at ``where``) when ``add``; a hit."""
        self.hit = True
        out = []
        found = False
        for p in params:
            if p.name == self.leaf:
                found = True
                out.append(replace(p, value=self._placed(p.value.span)))
            else:
                out.append(p)
        if not found and add:
            out.append(
                ast.Param(self.leaf, self._placed(where), span=where, origin=self.value.origin)
            )
        return tuple(out)

    def run(self) -> ast.Mission:
        stmts = list(self.mission.statements)
        modes = {id(m.node): m.name for m in modes_of(self.mission)}
        self._top(stmts)
        self._sections(stmts)
        self._sensors(stmts)
        self._leader(stmts)
        self._team(stmts)
        self._per_robot(stmts)
        for i, stmt in enumerate(stmts):
            if isinstance(stmt, ast.Chain):
                phases = tuple(self._mode(p, modes[id(p)]) for p in stmt.phases)
                stmts[i] = replace(stmt, phases=phases)
            elif isinstance(stmt, ast.ModeStmt):
                stmts[i] = self._mode(stmt, stmt.name)
        return replace(self.mission, statements=tuple(stmts))

    def _top(self, stmts: list[ast.Statement]) -> None:
        if self.quals or self.leaf not in TOP_LEVEL:
            return
        self.hit = True
        origin = self.value.origin
        if self.leaf in ("world", "robot"):
            if not isinstance(self.value, (ast.Word, ast.Text)):
                got = format_value(self.value)
                raise ParameterError(self.leaf, f'needs a name or a "path", got {got}')
            cls = ast.WorldRef if self.leaf == "world" else ast.RobotRef
            for i, stmt in enumerate(stmts):
                if isinstance(stmt, cls):
                    stmts[i] = cls(self.value.text, span=stmt.span, origin=origin)
                    return
            stmts.append(cls(self.value.text, span=self.mission.span, origin=origin))
            return
        canonical = SETTING_ALIASES.get(self.leaf, self.leaf)
        for i, stmt in enumerate(stmts):
            # ``--set dynamics=...`` replaces a written ``integration``, and the other way round.
            if isinstance(stmt, ast.Setting) and SETTING_ALIASES.get(stmt.name, stmt.name) == canonical:
                stmts[i] = replace(stmt, value=self._placed(stmt.value.span), origin=origin)
                return
        here = self.mission.span
        stmts.append(ast.Setting(self.leaf, self._placed(here), span=here, origin=origin))

    def _sections(self, stmts: list[ast.Statement]) -> None:
        for section, table in SECTION_SPECS.items():
            if self.leaf not in table or not self._match({section}):
                continue
            where = [
                i
                for i, s in enumerate(stmts)
                if isinstance(s, ast.SectionStmt) and s.section == section
            ]
            holders = [i for i in where if any(p.name == self.leaf for p in _params_of(stmts[i]))]
            for i in holders or where[-1:]:
                stmt = stmts[i]
                assert isinstance(stmt, ast.SectionStmt)
                stmts[i] = replace(stmt, params=self._params(stmt.params, stmt.span))
            if not where:
                here = self.mission.span
                stmts.append(ast.SectionStmt(section, self._params((), here), span=here))

    def _sensors(self, stmts: list[ast.Statement]) -> None:
        """``gps.noise`` in the statement of the instance ``gps``, written or added there."""
        for i, stmt in enumerate(stmts):
            if isinstance(stmt, ast.SensorStmt) and self.leaf in sensor_specs(stmt.kind.text) and self._match({stmt.name.text}):
                stmts[i] = replace(stmt, params=self._params(stmt.params, stmt.span))

    def _leader(self, stmts: list[ast.Statement]) -> None:
        if not self._match({"leader"}):
            return
        waypoints = [s for s in stmts if isinstance(s, ast.LeaderWaypoints)]
        if waypoints:
            if self.leaf in WAYPOINT_SPECS:
                i = stmts.index(waypoints[0])
                stmts[i] = replace(
                    waypoints[0], params=self._params(waypoints[0].params, waypoints[0].span)
                )
            return
        if self.leaf not in LEADER_SPECS:
            return
        for i, s in enumerate(stmts):
            if isinstance(s, ast.LeaderAt) and any(p.name == self.leaf for p in s.params):
                stmts[i] = replace(s, params=self._params(s.params, s.span, add=False))
        sets = [i for i, s in enumerate(stmts) if isinstance(s, ast.LeaderSet)]
        if sets:
            first = stmts[sets[0]]
            assert isinstance(first, ast.LeaderSet)
            stmts[sets[0]] = replace(first, params=self._params(first.params, first.span))
        else:
            here = self.mission.span
            stmts.insert(0, ast.LeaderSet(self._params((), here), span=here))

    def _team(self, stmts: list[ast.Statement]) -> None:
        if not self._match({"team"}):
            return
        index = next((i for i, s in enumerate(stmts) if isinstance(s, ast.TeamStmt)), None)
        team = stmts[index] if index is not None else ast.TeamStmt(None, span=self.mission.span)
        assert isinstance(team, ast.TeamStmt)
        if self.leaf == "count" and self.quals == ["team"]:
            if not isinstance(self.value, ast.Quantity):
                got = format_value(self.value)
                raise ParameterError("team.count", f"needs a number, got {got}")
            self.hit = True
            span = team.count.span if team.count is not None else team.span
            team = replace(team, count=self._quantity(span))
        elif self.leaf in LAYOUT_SPECS:
            placement = team.placement or ast.Layout("line", span=team.span)
            if not isinstance(placement, ast.Layout):
                return
            params = self._params(placement.params, placement.span)
            team = replace(team, placement=replace(placement, params=params))
        else:
            return
        if index is None:
            stmts.insert(0, team)
        else:
            stmts[index] = team

    def _per_robot(self, stmts: list[ast.Statement]) -> None:
        """Replace the value wherever a robot or a link has its own (never add one)."""
        for i, stmt in enumerate(stmts):
            if isinstance(stmt, ast.FollowsStmt) and self._match(_law_names()):
                links = tuple(
                    replace(k, params=self._params(k.params, k.span, add=False))
                    if any(p.name == self.leaf for p in k.params)
                    else k
                    for k in stmt.links
                )
                stmts[i] = replace(stmt, links=links)
            elif isinstance(stmt, ast.RobotsStmt) and any(p.name == self.leaf for p in stmt.params):
                # serial.k reaches 'robot 3: serial k=..' and 'robot 3: k=..'; neighbour.range
                # reaches 'robot 3: neighbour range=..'.
                labels = {stmt.head} if stmt.kind in ("law", "section") else _law_names()
                if self._match(labels):
                    stmts[i] = replace(stmt, params=self._params(stmt.params, stmt.span, add=False))

    def _mode(self, node: M, name: str) -> M:
        if self.leaf == "dwell" and self._match({name}):
            if not isinstance(self.value, ast.Quantity):
                raise ParameterError("dwell", f"needs a time, got {format_value(self.value)}")
            self.hit = True
            span = node.dwell.span if node.dwell is not None else node.span
            return replace(node, dwell=self._quantity(span))
        return replace(node, body=self._body(node.body, name))

    def _body(self, body: ast.Body, mode: str) -> ast.Body:
        if isinstance(body, ast.Term):
            return self._term(body, mode)
        params = body.params
        if self.leaf in BLEND_SPECS and self._match({mode, "blend"}):
            params = self._params(params, body.span)
        return replace(body, params=params, terms=tuple(self._term(t, mode) for t in body.terms))

    def _term(self, term: ast.Term, mode: str) -> ast.Term:
        if self.leaf in law_specs(term.behaviour) and self._match({mode, term.behaviour}):
            return replace(term, params=self._params(term.params, term.span))
        return term


def _law_names() -> set[str]:
    from fctl.registry.laws import law_names

    return set(law_names())


def _params_of(stmt: ast.Statement) -> tuple[ast.Param, ...]:
    return stmt.params if isinstance(stmt, ast.SectionStmt) else ()


def _with_origin(value: ast.Value, origin: str) -> ast.Value:
    """The value with ``origin`` on it and on every node inside it."""
    return _deep(value, origin=origin)


def _deep(node: Any, **changes: Any) -> Any:
    """``node`` with ``changes`` (span, origin) made to it and to every node inside it."""
    inner: dict[str, Any] = {}
    for f in fields(node):
        if not f.compare:
            continue
        child = getattr(node, f.name)
        if isinstance(child, ast.Node):
            inner[f.name] = _deep(child, **changes)
        elif isinstance(child, tuple):
            inner[f.name] = tuple(
                _deep(c, **changes) if isinstance(c, ast.Node) else c for c in child
            )
    return replace(node, **changes, **inner)


def _plain(err: FctlError) -> str:
    return err.message + (f" ({err.hint})" if err.hint else "")


# ---- sweeps ---------------------------------------------------------------------------------


def expand_values(values: ast.SweepRange | ast.SweepList, *, seeds: bool = False) -> list[str]:
    """The values of a sweep item as override text; SweepProblem when they make no sense."""
    if isinstance(values, ast.SweepList):
        out = []
        for v in values.values:
            if seeds:
                out.append(str(_seed(v)))
            else:
                out.append(format_value(v))
        return out
    low, high, step = values.low, values.high, values.step
    unit = low.unit
    if high.unit != unit or (step is not None and step.unit not in ("", unit)):
        raise SweepProblem("write both ends and the step in one unit", values)
    if seeds:
        _seed(low)
        _seed(high)
        if step is not None:
            _seed(step)
    try:
        a = Decimal(format_number(low.magnitude))
        b = Decimal(format_number(high.magnitude))
        s = Decimal(format_number(step.magnitude)) if step is not None else Decimal(1)
    except InvalidOperation:  # pragma: no cover - format_number always gives a decimal
        raise SweepProblem("cannot read the range", values) from None
    if s <= 0:
        raise SweepProblem("the step must be positive", step or values)
    if b < a:
        raise SweepProblem("the range ends before it starts", values, hint="write LOW..HIGH")
    count = int((b - a) / s) + 1
    if count > MAX_SWEEP_VALUES:
        raise SweepProblem(
            f"{count} values are more than {MAX_SWEEP_VALUES}", values, hint="use a larger step"
        )
    # Decimal steps keep 0.2..0.8 step 0.2 at exactly 0.2, 0.4, 0.6, 0.8.
    return [_decimal_text(a + i * s) + unit for i in range(count)]


def _decimal_text(d: Decimal) -> str:
    text = format(d.normalize(), "f")
    return "0" if text in ("-0", "") else text


def _seed(v: ast.Node) -> int:
    if (
        not isinstance(v, ast.Quantity)
        or v.unit
        or v.magnitude != int(v.magnitude)
        or not 0 <= v.magnitude <= MAX_SEED
    ):
        raise SweepProblem(f"a seed is {SEED_RULE}", v)
    return int(v.magnitude)


def sweep_of(mission: ast.Mission, seed: int) -> Sweep | None:
    """The mission's Sweep, or None when it has no ``sweep`` statement (checked first)."""
    stmts = [s for s in mission.statements if isinstance(s, ast.SweepStmt)]
    if not stmts:
        return None
    parameters: dict[str, tuple[str, ...]] = {}
    seeds: tuple[int, ...] = (seed,)
    for stmt in stmts:
        for item in stmt.items:
            if isinstance(item, ast.SweepSeeds):
                seeds = tuple(int(v) for v in expand_values(item.values, seeds=True))
            else:
                parameters[item.name] = tuple(expand_values(item.values))
    sweep = Sweep(parameters, seeds)
    return sweep
