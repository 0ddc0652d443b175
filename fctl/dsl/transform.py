"""The lark parse tree of a mission -> ``fctl.dsl.ast`` nodes, with spans.

One method per grammar rule (``mission.lark``); sugar is resolved here, so the syntax tree has
one node per meaning. Problems a rule cannot see (numbers out of range, unknown units, a keyword
used as a value) are collected as located errors, not raised, so a file reports all of them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from lark import Token, Transformer, Tree, v_args
from lark.exceptions import VisitError

from fctl.dsl import ast
from fctl.dsl.diagnostics import suggest
from fctl.dsl.format import format_number
from fctl.dsl.schema import DEFAULT_CONVERGED_TOLERANCE, FAMILY_METRICS, FOLLOWS_SPECS, GRAPHS
from fctl.dsl.units import MAX_MAGNITUDE, MAX_WHOLE, UNITS
from fctl.errors import FctlError, SourceError, Span
from fctl.scenario import timefn

_NUMBER = re.compile(r"([+-]?(?:\d+(?:\.\d+)?|\.\d+)(?:[eE][+-]?\d+)?)(.*)")
SWEEP_SYNTAX = "a sweep is written 'sweep NAME in A..B step S' or 'sweep NAME in V1, V2, ...'"


@dataclass(frozen=True)
class _Tag:
    """A piece of a construct on its way to its node: ``within 0.5`` -> ("within", q)."""

    tag: str
    value: Any


@v_args(meta=True)
class TreeBuilder(Transformer[Token, Any]):
    """Lark tree -> ast nodes; errors in numbers and units are collected, not raised."""

    def __init__(
        self,
        path: str,
        text: str,
        reserved: frozenset[str],
        event_rules: Mapping[str, str] | None = None,
        *,
        range_checked: bool = True,
    ) -> None:
        super().__init__()
        self.path = path
        # False for a --set value: a finite number out of range is left to the check of the
        # parameter it replaces, which names it, points at it and gives its own range.
        self.range_checked = range_checked
        self.reserved = reserved
        self.event_rules = dict(event_rules or {})  # generated rule evt_<i> -> event name
        self.lines = text.split("\n")
        self.errors: list[FctlError] = []

    # -- helpers --------------------------------------------------------------------------------
    def _span(self, meta: Any) -> Span:
        if getattr(meta, "empty", True):
            return ast.GENERATED
        return Span(self.path, meta.line, meta.column, meta.end_line, meta.end_column)

    def _token_span(self, tok: Token) -> Span:
        return Span(self.path, tok.line or 1, tok.column or 1, tok.end_line, tok.end_column)

    def _error(self, message: str, span: Span, hint: str | None = None) -> None:
        line = self.lines[span.line - 1] if 1 <= span.line <= len(self.lines) else None
        self.errors.append(SourceError(message, span, hint=hint, source_line=line))

    @staticmethod
    def _tags(children: Sequence[Any]) -> dict[str, Any]:
        return {c.tag: c.value for c in children if isinstance(c, _Tag)}

    @staticmethod
    def _of(children: Sequence[Any], cls: type) -> list[Any]:
        return [c for c in children if isinstance(c, cls)]

    # -- values ---------------------------------------------------------------------------------
    def quantity(self, meta: Any, children: list[Token]) -> ast.Quantity:
        tok = children[0]
        span = self._token_span(tok)
        match = _NUMBER.fullmatch(str(tok))
        assert match is not None  # the QUANTITY terminal has this shape
        number, unit = match.group(1), match.group(2)
        magnitude = float(number)
        # Whole numbers up to 2^32 - 1 pass here for seeds; every other use of a number is held
        # to MAX_MAGNITUDE again where it is converted (fctl.dsl.values).
        in_range = abs(magnitude) <= MAX_MAGNITUDE or (magnitude.is_integer() and 0 <= magnitude <= MAX_WHOLE)
        if not (in_range or (not self.range_checked and math.isfinite(magnitude))):
            self._error(
                f"number {number} is out of range",
                span,
                hint=f"numbers in a mission stay within ±{MAX_MAGNITUDE:g}"
                + (f"; seeds from 0 to {MAX_WHOLE}" if self.range_checked else ""),
            )
            magnitude = 0.0
        if unit and unit not in UNITS:
            self._error(
                f"unknown unit {unit!r}",
                span,
                hint=suggest(unit, UNITS) or "units: " + ", ".join(UNITS),
            )
            unit = ""
        return ast.Quantity(magnitude, unit, span=span)

    def word(self, meta: Any, children: list[Token]) -> ast.Word:
        return ast.Word(str(children[0]), span=self._token_span(children[0]))

    def text(self, meta: Any, children: list[Token]) -> ast.Text:
        return ast.Text(str(children[0])[1:-1], span=self._token_span(children[0]))

    def point(self, meta: Any, children: list[ast.Quantity]) -> ast.Point:
        return ast.Point(tuple(children), span=self._span(meta))

    def interval(self, meta: Any, children: list[ast.Quantity]) -> ast.Interval:
        return ast.Interval(children[0], children[1], span=self._span(meta))

    def ramp(self, meta: Any, children: list[ast.Quantity]) -> ast.RampValue:
        return ast.RampValue(children[0], children[1], children[2], span=self._span(meta))

    def param(self, meta: Any, children: list[Any]) -> ast.Param:
        value = children[1]
        if isinstance(value, ast.Word) and value.text in self.reserved:
            # "d0= until obstacle" reads "until" as a word value; say what went wrong instead.
            hint = f"{value.text!r} is a keyword"
            self._error("a parameter needs a value after '='", value.span, hint=hint)
        return ast.Param(str(children[0]), value, span=self._span(meta))

    # -- functions of time (fctl.scenario.timefn) -------------------------------------------
    def _fn(self, item: Any) -> timefn.Expr:
        """An operand of an expression as a timefn node; errors for names other than t."""
        if isinstance(item, ast.Expression):
            return item.fn
        if isinstance(item, ast.Quantity):
            factor = UNITS[item.unit][1] if item.unit else 1.0
            text = format_number(item.magnitude) + item.unit
            return timefn.Num(item.magnitude * factor, text)
        if isinstance(item, ast.Word):
            if item.text == "pi":
                return timefn.Num(math.pi, "pi")
            if item.text != "t":
                self._error(
                    f"unknown name {item.text!r} in an expression",
                    item.span,
                    hint="an expression may use the time t, pi, numbers and functions",
                )
            return timefn.Time()
        raise AssertionError(f"not an operand: {item!r}")  # the grammar allows no other

    def _binary(self, op: str, meta: Any, children: list[Any]) -> ast.Expression:
        fn = timefn.BinOp(op, self._fn(children[0]), self._fn(children[-1]))
        return ast.Expression(fn, span=self._span(meta))

    def expr_add(self, meta: Any, children: list[Any]) -> ast.Expression:
        return self._binary("+", meta, children)

    def expr_sub(self, meta: Any, children: list[Any]) -> ast.Expression:
        return self._binary("-", meta, children)

    def expr_mul(self, meta: Any, children: list[Any]) -> ast.Expression:
        return self._binary("*", meta, children)

    def expr_div(self, meta: Any, children: list[Any]) -> ast.Expression:
        return self._binary("/", meta, children)

    def expr_neg(self, meta: Any, children: list[Any]) -> ast.Expression:
        return ast.Expression(timefn.Neg(self._fn(children[0])), span=self._span(meta))

    def expr_group(self, meta: Any, children: list[Any]) -> ast.Expression:
        # Parentheses group; they leave no node (the formatter writes the ones needed).
        return ast.Expression(self._fn(children[0]), span=self._span(meta))

    def expr_compare(self, meta: Any, children: list[Any]) -> ast.Expression:
        op = str(children[1])
        fn = timefn.Compare(op, self._fn(children[0]), self._fn(children[2]))
        return ast.Expression(fn, span=self._span(meta))

    def expr_call(self, meta: Any, children: list[Any]) -> ast.Expression:
        name_tok, args = children[0], children[1:]
        name = str(name_tok)
        fns = tuple(self._fn(a) for a in args)
        known = timefn.FUNCTIONS.get(name)
        if known is None:
            self._error(
                f"unknown function {name!r}",
                self._token_span(name_tok),
                hint=suggest(name, timefn.FUNCTIONS) or "functions: " + ", ".join(timefn.FUNCTIONS),
            )
        else:
            low, high = known[0], known[1]
            if len(fns) < low or (high is not None and len(fns) > high):
                wanted = str(low) if high == low else f"at least {low}"
                self._error(
                    f"{name} takes {wanted} argument{'s' if wanted != '1' else ''}, got {len(fns)}",
                    self._token_span(name_tok),
                )
        for a, fn in zip(args, fns, strict=True):
            if isinstance(fn, timefn.Compare) and name != "if":
                self._error("a comparison is only the condition of if(...)", a.span)
        if name == "if" and fns and not isinstance(fns[0], timefn.Compare):
            self._error("the condition of if(...) is a comparison, e.g. if(t < 20s, 0.1, 0)", args[0].span)
        if name == "if" and any(isinstance(fn, timefn.Compare) for fn in fns[1:]):
            self._error("a comparison is only the condition of if(...)", self._span(meta))
        return ast.Expression(timefn.Call(name, fns), span=self._span(meta))

    def override_value(self, meta: Any, children: list[Any]) -> ast.Value:
        return children[0]

    # -- user code -----------------------------------------------------------------------------
    def use_file(self, meta: Any, children: list[Token]) -> ast.UseStmt:
        return ast.UseStmt(str(children[0])[1:-1], "file", span=self._span(meta))

    def use_module(self, meta: Any, children: list[Any]) -> ast.UseStmt:
        return ast.UseStmt(children[0], "module", span=self._span(meta))

    # -- the setting ----------------------------------------------------------------------------
    def start(self, meta: Any, children: list[Any]) -> ast.Mission:
        return ast.Mission(tuple(children), span=Span(self.path, 1, 1))

    def mission_name(self, meta: Any, children: list[Any]) -> ast.MissionName:
        return ast.MissionName(children[0].text, span=self._span(meta))

    def world(self, meta: Any, children: list[Any]) -> ast.WorldRef:
        return ast.WorldRef(children[0].text, span=self._span(meta))

    def robot(self, meta: Any, children: list[Any]) -> ast.RobotRef:
        return ast.RobotRef(children[0].text, span=self._span(meta))

    def team(self, meta: Any, children: list[Any]) -> ast.TeamStmt:
        count = next((c for c in children if isinstance(c, ast.Quantity)), None)
        placement = next(
            (c for c in children if isinstance(c, (ast.Layout, ast.PoseList, ast.StartList))), None
        )
        return ast.TeamStmt(count, placement, span=self._span(meta))

    def layout_kind(self, meta: Any, children: list[Token]) -> str:
        return str(children[0])

    def layout(self, meta: Any, children: list[Any]) -> ast.Layout:
        return ast.Layout(children[0], tuple(children[1:]), span=self._span(meta))

    def poses(self, meta: Any, children: list[ast.Point]) -> ast.PoseList:
        return ast.PoseList(tuple(children), span=self._span(meta))

    def starts(self, meta: Any, children: list[Token]) -> ast.StartList:
        names = tuple(ast.Word(str(t), span=self._token_span(t)) for t in children)
        return ast.StartList(names, span=self._span(meta))

    def link(self, meta: Any, children: list[Any]) -> ast.Link:
        params = tuple(c for c in children[2:] if isinstance(c, ast.Param))
        return ast.Link(children[0], children[1], params, span=self._span(meta))

    def robot_id(self, meta: Any, children: list[ast.Quantity]) -> ast.RobotId:
        high = children[1] if len(children) > 1 else None
        return ast.RobotId(children[0], high, span=self._span(meta))

    def _robots(self, meta: Any, children: list[Any], kind: str, **fields: Any) -> ast.RobotsStmt:
        ids = tuple(c for c in children if isinstance(c, ast.RobotId))
        params = tuple(c for c in children if isinstance(c, ast.Param))
        return ast.RobotsStmt(ids, kind, params=params, span=self._span(meta), **fields)

    def per_robot(self, meta: Any, children: list[Any]) -> ast.RobotsStmt:
        ids = tuple(c for c in children if isinstance(c, ast.RobotId))
        clause = children[-1]
        assert isinstance(clause, ast.RobotsStmt)  # built by a robot_* rule below
        return replace(clause, robots=ids, span=self._span(meta))

    def robot_section(self, meta: Any, children: list[Any]) -> ast.RobotsStmt:
        return self._robots(meta, children[1:], "section", head=children[0])

    def robot_profile(self, meta: Any, children: list[Any]) -> ast.RobotsStmt:
        return self._robots(meta, [], "profile", ref=children[0].text)

    def robot_law(self, meta: Any, children: list[Any]) -> ast.RobotsStmt:
        return self._robots(meta, children[1:], "law", head=str(children[0]))

    def robot_params(self, meta: Any, children: list[Any]) -> ast.RobotsStmt:
        return self._robots(meta, children, "params")

    def start_from(self, meta: Any, children: list[Any]) -> tuple[ast.Word, ast.Quantity]:
        return ast.Word(str(children[0]), span=self._token_span(children[0])), children[1]

    def start_pose(self, meta: Any, children: list[Any]) -> ast.StartStmt:
        params = tuple(c for c in children if isinstance(c, ast.Param))
        joined = next((c for c in children if isinstance(c, tuple)), None)
        source, joiner = (joined[1], joined[0]) if joined is not None else (None, None)
        return ast.StartStmt(children[0], source, params, joiner, span=self._span(meta))

    def follows(self, meta: Any, children: list[Any]) -> ast.FollowsStmt:
        links = [c for c in children if isinstance(c, ast.Link)]
        # The grammar gives the last link every parameter after it: those the statement takes
        # (``shared=on``) are the statement's, wherever they stand among the link's.
        params: tuple[ast.Param, ...] = ()
        if links:
            last = links[-1]
            params = tuple(p for p in last.params if p.name in FOLLOWS_SPECS)
            own = tuple(p for p in last.params if p.name not in FOLLOWS_SPECS)
            links[-1] = replace(last, params=own)
        return ast.FollowsStmt(tuple(links), params, span=self._span(meta))

    def graph_link(self, meta: Any, children: list[Any]) -> ast.GraphLink:
        return ast.GraphLink(children[0], children[1], tuple(children[2:]), span=self._span(meta))

    def links_list(self, meta: Any, children: list[ast.GraphLink]) -> ast.LinksStmt:
        # Every parameter belongs to its link: a list of links has no statement-wide ones.
        return ast.LinksStmt(links=tuple(children), span=self._span(meta))

    def links_named(self, meta: Any, children: list[Any]) -> ast.LinksStmt:
        name = ast.Word(str(children[0]), span=self._token_span(children[0]))
        named = [g for g in GRAPHS if g != "within"]
        if name.text not in named:
            hint = suggest(name.text, GRAPHS) or "e.g. 'links 1-2, 2-3', 'links ring', 'links complete', 'links within 2m'"
            self._error(f"unknown graph {name.text!r}: links are listed (1-2, 2-3) or named ({', '.join(named)}, within R)", name.span, hint=hint)
        return ast.LinksStmt(graph=name, params=tuple(children[1:]), span=self._span(meta))

    def within_word(self, meta: Any, children: list[Token]) -> ast.Word:
        return ast.Word(str(children[0]), span=self._token_span(children[0]))

    def links_within(self, meta: Any, children: list[Any]) -> ast.LinksStmt:
        return ast.LinksStmt(graph=children[0], radius=children[1], params=tuple(children[2:]), span=self._span(meta))

    def shape(self, meta: Any, children: list[ast.Point]) -> ast.ShapeStmt:
        return ast.ShapeStmt(tuple(children), span=self._span(meta))

    def leader_word(self, meta: Any, children: list[Token]) -> ast.LeaderNone:
        word = str(children[0])
        if word != "none":
            self._error(
                f"unexpected word {word!r} after 'leader'",
                self._token_span(children[0]),
                hint=suggest(word, ("none", "avoids", "at", "waypoints"))
                or "leader takes settings (leader v=0.1 omega=0), 'at T ...', 'waypoints ...', 'avoids' or 'none'",
            )
        return ast.LeaderNone(span=self._span(meta))

    def leader_set(self, meta: Any, children: list[ast.Param]) -> ast.LeaderSet:
        return ast.LeaderSet(tuple(children), span=self._span(meta))

    def leader_at(self, meta: Any, children: list[Any]) -> ast.LeaderAt:
        return ast.LeaderAt(children[0], tuple(children[1:]), span=self._span(meta))

    def leader_waypoints(self, meta: Any, children: list[Any]) -> ast.LeaderWaypoints:
        points = tuple(self._of(children, ast.Point))
        params = tuple(self._of(children, ast.Param))
        return ast.LeaderWaypoints(points, params, span=self._span(meta))

    def leader_avoids(self, meta: Any, children: list[Any]) -> ast.LeaderAvoids:
        return ast.LeaderAvoids(span=self._span(meta))

    def section_name(self, meta: Any, children: list[Token]) -> str:
        return str(children[0])

    def section(self, meta: Any, children: list[Any]) -> ast.SectionStmt:
        return ast.SectionStmt(children[0], tuple(children[1:]), span=self._span(meta))

    def sensor_named(self, meta: Any, children: list[Any]) -> ast.SensorStmt:
        name = ast.Word(str(children[0]), span=self._token_span(children[0]))
        kind = ast.Word(str(children[1]), span=self._token_span(children[1]))
        return ast.SensorStmt(name, kind, tuple(children[2:]), span=self._span(meta))

    def sensor_short(self, meta: Any, children: list[Any]) -> ast.SensorStmt:
        kind = ast.Word(str(children[0]), span=self._token_span(children[0]))
        return ast.SensorStmt(kind, kind, tuple(children[1:]), span=self._span(meta))

    def duration(self, meta: Any, children: list[Any]) -> ast.Setting:
        return ast.Setting("duration", children[0], span=self._span(meta))

    def seed(self, meta: Any, children: list[Any]) -> ast.Setting:
        return ast.Setting("seed", children[0], span=self._span(meta))

    def dynamics_kind(self, meta: Any, children: list[Token]) -> ast.Word:
        return ast.Word(str(children[0]), span=self._token_span(children[0]))

    def dynamics(self, meta: Any, children: list[Any]) -> ast.Setting:
        return ast.Setting("dynamics", children[0], span=self._span(meta))

    def integration(self, meta: Any, children: list[Any]) -> ast.Setting:
        return ast.Setting("integration", children[0], span=self._span(meta))

    def collisions(self, meta: Any, children: list[Token]) -> ast.Setting:
        word = ast.Word(str(children[0]), span=self._token_span(children[0]))
        return ast.Setting("collisions", word, span=self._span(meta))

    def simulator(self, meta: Any, children: list[Token]) -> ast.Setting:
        word = ast.Word(str(children[0]), span=self._token_span(children[0]))
        return ast.Setting("simulator", word, span=self._span(meta))

    def trajectory(self, meta: Any, children: list[Token]) -> ast.Setting:
        word = ast.Word(str(children[0]), span=self._token_span(children[0]))
        return ast.Setting("trajectory", word, span=self._span(meta))

    def hop_delay(self, meta: Any, children: list[Any]) -> ast.Setting:
        return ast.Setting("hop_delay", children[0], span=self._span(meta))

    # -- behaviours -----------------------------------------------------------------------------
    def term(self, meta: Any, children: list[Any]) -> ast.Term:
        return ast.Term(str(children[0]), tuple(children[1:]), span=self._span(meta))

    def blend(self, meta: Any, children: list[Any]) -> ast.Blend:
        params = tuple(self._of(children, ast.Param))
        terms = tuple(self._of(children, ast.Term))
        return ast.Blend(params, terms, span=self._span(meta))

    def phase_name(self, meta: Any, children: list[Token]) -> _Tag:
        return _Tag("name", str(children[0]))

    def dwell(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("dwell", children[0])

    def final(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("final", True)

    def until(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("exit", ast.Until(children[0], span=self._span(meta)))

    def for_time(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("exit", ast.For(children[0], span=self._span(meta)))

    def phase(self, meta: Any, children: list[Any]) -> ast.Phase:
        tags = self._tags(children)
        body = next(c for c in children if isinstance(c, (ast.Term, ast.Blend)))
        return ast.Phase(
            body,
            name=tags.get("name"),
            dwell=tags.get("dwell"),
            final=tags.get("final", False),
            exit=tags.get("exit"),
            span=self._span(meta),
        )

    def chain(self, meta: Any, children: list[ast.Phase]) -> ast.Chain:
        return ast.Chain(tuple(children), span=self._span(meta))

    def mode(self, meta: Any, children: list[Any]) -> ast.ModeStmt:
        tags = self._tags(children)
        return ast.ModeStmt(
            str(children[0]),
            children[1],
            dwell=tags.get("dwell"),
            final=tags.get("final", False),
            span=self._span(meta),
        )

    def priority(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("priority", children[0])

    def edge(self, meta: Any, children: list[Any]) -> ast.EdgeStmt:
        source = ast.Word(str(children[0]), span=self._token_span(children[0]))
        target = ast.Word(str(children[1]), span=self._token_span(children[1]))
        tags = self._tags(children)
        return ast.EdgeStmt(
            source, target, children[2], priority=tags.get("priority"), span=self._span(meta)
        )

    # -- guards ---------------------------------------------------------------------------------
    def or_guard(self, meta: Any, children: list[Any]) -> ast.AnyOf:
        return ast.AnyOf(tuple(children), span=self._span(meta))

    def and_guard(self, meta: Any, children: list[Any]) -> ast.AllOf:
        return ast.AllOf(tuple(children), span=self._span(meta))

    def negation(self, meta: Any, children: list[Any]) -> ast.NotG:
        return ast.NotG(children[0], span=self._span(meta))

    def scope(self, meta: Any, children: list[Token]) -> _Tag:
        return _Tag("scope", str(children[0]))

    def event(self, meta: Any, children: list[Any]) -> ast.Event:
        tags = self._tags(children)
        ev = next(c for c in children if isinstance(c, ast.Event))
        return replace(ev, scope=tags.get("scope", "self"), span=self._span(meta))

    def within(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("value", children[0])

    def cmp(self, meta: Any, children: list[Token]) -> str:
        return str(children[0])

    # The slots of event syntax templates: each becomes a field of ast.Event.
    def evslot_value(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("value", children[0])

    def evslot_duration(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("duration", children[0])

    def evslot_hysteresis(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("hysteresis", children[0])

    def evslot_cmp(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("cmp", children[0])

    def evslot_field(self, meta: Any, children: list[Token]) -> _Tag:
        return _Tag("field", ast.Word(f"{children[0]}.{children[1]}", span=self._span(meta)))

    def _registered_event(self, kind: str, meta: Any, children: list[Any]) -> ast.Event:
        """A registered event's rule: its slots become fields; its ``validate`` may object."""
        from fctl.registry.events import get_event

        tags = self._tags(children)
        span = self._span(meta)
        validate = get_event(kind).validate
        problem = validate(tags) if validate is not None else None
        if problem is not None:
            self._error(problem[0], span, hint=problem[1])
        return ast.Event(
            kind,
            value=tags.get("value"),
            duration=tags.get("duration"),
            hysteresis=tags.get("hysteresis"),
            field=tags.get("field"),
            span=span,
        )

    # -- expectations ---------------------------------------------------------------------------
    def expect(self, meta: Any, children: list[Any]) -> ast.Node:
        return replace(children[0], span=self._span(meta))

    def exp_no_collision(self, meta: Any, children: list[Any]) -> ast.ExpectNoCollision:
        return ast.ExpectNoCollision(span=self._span(meta))

    def exp_complete(self, meta: Any, children: list[Any]) -> ast.ExpectComplete:
        return ast.ExpectComplete(span=self._span(meta))

    def metric(self, meta: Any, children: list[Token]) -> str:
        return "_".join(str(c) for c in children)

    def family_metric(self, meta: Any, children: list[Any]) -> str:
        words = [str(c) for c in children] if len(children) == 2 else [str(children[0]), "error"]
        name = "_".join(words)
        if name not in FAMILY_METRICS:
            written = " ".join(words)
            known = [m.replace("_", " ") for m in FAMILY_METRICS if m != "laplacian_mode"]
            self._error(
                f"unknown measure {written!r}",
                self._token_span(children[0]),
                hint=suggest(written, known) or f"the formation families' measures: {', '.join(known)}, laplacian mode K",
            )
        return name

    def laplacian_mode(self, meta: Any, children: list[Any]) -> _Tag:
        word = str(children[0])
        if word != "laplacian":
            self._error(f"unknown measure '{word} mode'", self._token_span(children[0]), hint="laplacian mode K: the error's part along the K-th eigenvalue of the graph's Laplacian")
        return _Tag("index", children[1])

    @staticmethod
    def _metric(children: Sequence[Any]) -> str:
        # A Laplacian mode is a metric with its number (a tag), every other metric a word.
        return children[0] if isinstance(children[0], str) else "laplacian_mode"

    def of_robot(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("robot", children[0])

    def after(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("after", children[0])

    def over(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("over", (children[0], children[1]))

    def exp_value(self, meta: Any, children: list[Any]) -> _Tag:
        value = children[0]
        if not isinstance(value, (ast.Quantity, ast.Expression)):
            # A lone name (t, pi): an expression of one operand.
            value = ast.Expression(self._fn(value), span=value.span)
        return _Tag("value", value)

    def tolerance(self, meta: Any, children: list[Any]) -> _Tag:
        percent = len(children) > 1
        return _Tag("tolerance", ast.Tolerance(children[0], percent, span=self._span(meta)))

    def exp_compare(self, meta: Any, children: list[Any]) -> ast.ExpectCompare:
        tags = self._tags(children)
        metric, op = self._metric(children), next(c for c in children[1:] if isinstance(c, str))
        after, until = tags.get("after"), None
        if "over" in tags:
            after, until = tags["over"]
        return ast.ExpectCompare(
            metric,
            op,
            tags["value"],
            robot=tags.get("robot"),
            after=after,
            tolerance=tags.get("tolerance"),
            until=until,
            index=tags.get("index"),
            span=self._span(meta),
        )

    def exp_decay(self, meta: Any, children: list[Any]) -> ast.ExpectDecay:
        tags = self._tags(children)
        start, end = tags["over"]
        return ast.ExpectDecay(
            self._metric(children),
            tags["value"],
            start,
            end,
            robot=tags.get("robot"),
            tolerance=tags.get("tolerance"),
            index=tags.get("index"),
            span=self._span(meta),
        )

    def exp_mode(self, meta: Any, children: list[Any]) -> ast.ExpectMode:
        tags = self._tags(children)
        name = ast.Word(str(children[0]), span=self._token_span(children[0]))
        return ast.ExpectMode(
            name.text, children[1], robot=tags.get("robot"), span=self._span(meta)
        )

    def exp_converged(self, meta: Any, children: list[Any]) -> ast.ExpectCompare:
        # Sugar: "converged within TOL by T" means the error stays below TOL from T on.
        tags = self._tags(children)
        by = next(c for c in children if isinstance(c, ast.Quantity))
        tol = tags.get("value") or ast.Quantity(DEFAULT_CONVERGED_TOLERANCE, span=self._span(meta))
        return ast.ExpectCompare(
            "error", "<", tol, robot=tags.get("robot"), after=by, span=self._span(meta)
        )

    # -- sweeps ---------------------------------------------------------------------------------
    def dotted(self, meta: Any, children: list[Token]) -> str:
        return ".".join(str(c) for c in children)

    def step(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("step", children[0])

    def sweep_range(self, meta: Any, children: list[Any]) -> ast.SweepRange:
        tags = self._tags(children)
        return ast.SweepRange(children[0], children[1], tags.get("step"), span=self._span(meta))

    def _sweep_values(self, value: Any) -> ast.SweepRange | ast.SweepList:
        if isinstance(value, ast.SweepRange):
            return value
        return ast.SweepList((value,), span=value.span)

    def sweep_param(self, meta: Any, children: list[Any]) -> ast.SweepParam:
        return ast.SweepParam(children[0], self._sweep_values(children[1]), span=self._span(meta))

    def sweep_seeds(self, meta: Any, children: list[Any]) -> ast.SweepSeeds:
        return ast.SweepSeeds(self._sweep_values(children[0]), span=self._span(meta))

    def sweep_more(self, meta: Any, children: list[Any]) -> _Tag:
        return _Tag("more", children[0])

    def sweep(self, meta: Any, children: list[Any]) -> ast.SweepStmt:
        # "k in 0.5, 1, 2" arrives as an item and two loose values: join them to the item.
        items: list[Any] = []
        for child in children:
            if isinstance(child, _Tag):
                prev = items[-1] if items else None
                if prev is None:
                    self._error(SWEEP_SYNTAX, child.value.span)
                    continue
                if not isinstance(prev.values, ast.SweepList):
                    message = "a list of values cannot follow a range"
                    self._error(message, child.value.span, hint=SWEEP_SYNTAX)
                    continue
                values = replace(prev.values, values=prev.values.values + (child.value,))
                items[-1] = replace(prev, values=values)
            else:
                items.append(child)
        return ast.SweepStmt(tuple(items), span=self._span(meta))

    def __default__(self, data: str, children: list[Any], meta: Any) -> Any:
        kind = self.event_rules.get(str(data))
        if kind is not None:
            return self._registered_event(kind, meta, children)
        raise AssertionError(f"grammar rule {data!r} has no builder")  # a grammar/builder mismatch

    def transform(self, tree: Tree[Token]) -> Any:
        try:
            return super().transform(tree)
        except VisitError as err:  # only a bug here can get this far; keep its real cause
            raise err.orig_exc from None
