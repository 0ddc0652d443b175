"""The canonical text of a mission: ``format_mission(tree)``, which parses back to ``tree``.

One statement per line, each ``then`` of a chain on its own indented line, single spaces,
numbers in their shortest exact form with the unit they were written in, a blank line between
groups of statements (setting, leader, sensors, behaviour, expectations, sweeps). Comments are
not part of the tree, so ``fctl fmt`` drops them.
"""

from __future__ import annotations

import re

from fctl.dsl import ast

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

# The text of each metric of ExpectCompare.
_METRIC_TEXT = {
    "error": "error",
    "rms_error": "rms error",
    "lost": "lost",
    "collisions": "collisions",
    "switches": "switches",
    "zeno": "zeno",
    "min_distance": "min distance",
    "min_obstacle_distance": "min obstacle distance",
    "displacement_error": "displacement error",
    "distance_error": "distance error",
    "bearing_error": "bearing error",
    "centroid_drift": "centroid drift",
    "scale_change": "scale change",
    "laplacian_mode": "laplacian mode",
}

_SETTING_KEYWORD = {
    "duration": "duration",
    "seed": "seed",
    "dynamics": "dynamics",
    "integration": "integration",
    "collisions": "collisions",
    "simulator": "simulator",
    "trajectory": "trajectory",
    "hop_delay": "hop delay",
}


def format_mission(mission: ast.Mission) -> str:
    """The canonical text of ``mission``, ending with a newline ("" for an empty mission)."""
    out: list[str] = []
    previous = None
    for stmt in mission.statements:
        group = _group(stmt)
        if previous is not None and group != previous:
            out.append("")
        out.append(format_statement(stmt))
        previous = group
    return "\n".join(out) + "\n" if out else ""


def format_source(mission: ast.Mission) -> str:
    """Like ``format_mission``, keeping the comments of ``mission.source``.

    A comment on a line of its own goes before the statement it precedes or sits in. A
    trailing comment (after code on its line) stays at the end of that line when the
    statement keeps its line count, else it moves to its own line above. Comments after the
    last statement stay last, so ``fctl fmt`` loses none.
    """
    comments = _comments(mission.source)
    out: list[str] = []
    previous = None
    k = 0
    for stmt in mission.statements:
        start = stmt.span.line
        end = stmt.span.end_line or stmt.span.line
        mine: list[tuple[int, str, bool]] = []
        while k < len(comments) and comments[k][0] <= end:
            mine.append(comments[k])
            k += 1
        group = _group(stmt)
        if previous is not None and group != previous:
            out.append("")
        lines = format_statement(stmt).split("\n")
        keeps_lines = len(lines) == end - start + 1
        for line, text, trailing in mine:
            if trailing and keeps_lines and line >= start:
                lines[line - start] += "  " + text
            else:
                out.append(text)
        out.extend(lines)
        previous = group
    rest = [text for _, text, _ in comments[k:]]
    if rest and out:
        out.append("")
    out.extend(rest)
    return "\n".join(out) + "\n" if out else ""


def _comments(source: str) -> list[tuple[int, str, bool]]:
    """(line, text, trailing) of every comment; a '#' inside "quotes" does not start one.

    ``trailing``: the comment follows code on its line.
    """
    found = []
    for number, line in enumerate(source.split("\n"), start=1):
        quoted = False
        for i, ch in enumerate(line):
            if ch == '"':
                quoted = not quoted
            elif ch == "#" and not quoted:
                found.append((number, line[i:].rstrip(), bool(line[:i].strip())))
                break
    return found


def _group(stmt: ast.Statement) -> str:
    if isinstance(stmt, ast.UseStmt):
        return "use"
    if isinstance(stmt, (ast.LeaderSet, ast.LeaderAt, ast.LeaderWaypoints, ast.LeaderAvoids, ast.LeaderNone)):
        return "leader"
    if isinstance(stmt, (ast.SectionStmt, ast.SensorStmt)):
        return "sensors"
    if isinstance(stmt, (ast.Chain, ast.ModeStmt, ast.EdgeStmt)):
        return "behaviour"
    if isinstance(stmt, ast.EXPECTATIONS):
        return "expect"
    if isinstance(stmt, ast.SweepStmt):
        return "sweep"
    if isinstance(stmt, ast.RobotsStmt):
        return "robots"
    return "setting"


def format_statement(stmt: ast.Statement) -> str:
    """One statement (a chain may span several lines)."""
    if isinstance(stmt, ast.UseStmt):
        return f"use {format_value(ast.Text(stmt.ref)) if stmt.kind == 'file' else stmt.ref}"
    if isinstance(stmt, ast.MissionName):
        return f"mission {_ref(stmt.name)}"
    if isinstance(stmt, ast.WorldRef):
        return f"world {_ref(stmt.ref)}"
    if isinstance(stmt, ast.RobotRef):
        return f"robot {_ref(stmt.ref)}"
    if isinstance(stmt, ast.RobotsStmt):
        return format_robots(stmt)
    if isinstance(stmt, ast.TeamStmt):
        parts = ["team"]
        if stmt.count is not None:
            parts.append(format_value(stmt.count))
        if stmt.placement is not None:
            parts.append(_placement(stmt.placement))
        return " ".join(parts)
    if isinstance(stmt, ast.StartStmt):
        head = f"start {format_value(stmt.robot)}"
        if stmt.source is not None:
            head += f" from {format_value(stmt.source)}"
        return _join(head, _params(stmt.params))
    if isinstance(stmt, ast.FollowsStmt):
        links = ", ".join(
            _join(f"{format_value(k.follower)} -> {format_value(k.target)}", _params(k.params))
            for k in stmt.links
        )
        return _join(f"follows {links}", _params(stmt.params))
    if isinstance(stmt, ast.LinksStmt):
        return format_links(stmt)
    if isinstance(stmt, ast.ShapeStmt):
        return "shape at " + ", ".join(format_value(p) for p in stmt.points)
    if isinstance(stmt, ast.LeaderNone):
        return "leader none"
    if isinstance(stmt, ast.LeaderSet):
        return _join("leader", _params(stmt.params))
    if isinstance(stmt, ast.LeaderAt):
        return _join(f"leader at {format_value(stmt.time)}", _params(stmt.params))
    if isinstance(stmt, ast.LeaderWaypoints):
        points = ", ".join(format_value(p) for p in stmt.points)
        return _join(f"leader waypoints {points}", _params(stmt.params))
    if isinstance(stmt, ast.LeaderAvoids):
        return "leader avoids"
    if isinstance(stmt, ast.SectionStmt):
        return _join(stmt.section, _params(stmt.params))
    if isinstance(stmt, ast.SensorStmt):
        # The instance named after its kind is written in the short form.
        head = stmt.kind.text if stmt.name == stmt.kind else f"{stmt.name.text} = {stmt.kind.text}"
        return _join(f"sensor {head}", _params(stmt.params))
    if isinstance(stmt, ast.Setting):
        return f"{_SETTING_KEYWORD[stmt.name]} {format_value(stmt.value)}"
    if isinstance(stmt, ast.Chain):
        return "\n    then ".join(format_phase(p) for p in stmt.phases)
    if isinstance(stmt, ast.ModeStmt):
        text = f"mode {stmt.name}: {format_body(stmt.body)}"
        return text + _options(stmt.dwell, stmt.final)
    if isinstance(stmt, ast.EdgeStmt):
        text = f"{stmt.source.text} -> {stmt.target.text} when {format_guard(stmt.guard)}"
        if stmt.priority is not None:
            text += f" priority {format_value(stmt.priority)}"
        return text
    if isinstance(stmt, ast.ExpectNoCollision):
        return "expect no collision"
    if isinstance(stmt, ast.ExpectComplete):
        return "expect complete"
    if isinstance(stmt, ast.ExpectCompare):
        text = f"expect {_metric_text(stmt)}"
        if stmt.robot is not None:
            text += f" of robot {format_value(stmt.robot)}"
        text += f" {stmt.op} {format_value(stmt.value)}{_tolerance(stmt.tolerance)}"
        if stmt.until is not None and stmt.after is not None:
            text += f" over {format_value(stmt.after)}..{format_value(stmt.until)}"
        elif stmt.after is not None:
            text += f" after {format_value(stmt.after)}"
        return text
    if isinstance(stmt, ast.ExpectDecay):
        text = f"expect {_metric_text(stmt)}"
        if stmt.robot is not None:
            text += f" of robot {format_value(stmt.robot)}"
        text += f" decays at rate {format_value(stmt.rate)}{_tolerance(stmt.tolerance)}"
        return text + f" over {format_value(stmt.start)}..{format_value(stmt.end)}"
    if isinstance(stmt, ast.ExpectMode):
        text = f"expect mode {stmt.mode} at {format_value(stmt.at)}"
        if stmt.robot is not None:
            text += f" of robot {format_value(stmt.robot)}"
        return text
    if isinstance(stmt, ast.SweepStmt):
        return "sweep " + ", ".join(_sweep_item(i) for i in stmt.items)
    raise ValueError(f"not a statement: {stmt!r}")


def format_robots(stmt: ast.RobotsStmt) -> str:
    """``robot 3: ...`` for one robot, ``robots 2, 4..5: ...`` for several."""
    ids = ", ".join(
        format_value(r.low) + (f"..{format_value(r.high)}" if r.high is not None else "")
        for r in stmt.robots
    )
    one = len(stmt.robots) == 1 and stmt.robots[0].high is None
    head = f"{'robot' if one else 'robots'} {ids}:"
    if stmt.kind == "profile":
        return f"{head} profile {_ref(stmt.ref)}"
    return _join(_join(head, stmt.head), _params(stmt.params))


def _metric_text(stmt: ast.ExpectCompare | ast.ExpectDecay) -> str:
    text = _METRIC_TEXT[stmt.metric]
    return text if stmt.index is None else f"{text} {format_value(stmt.index)}"


def format_links(stmt: ast.LinksStmt) -> str:
    """``links 1-2 d=1.2, 2-3``, or a named graph with its parameters: ``links within 2m d=1``."""
    if stmt.graph is None:
        links = ", ".join(
            _join(f"{format_value(k.a)}-{format_value(k.b)}", _params(k.params)) for k in stmt.links
        )
        return f"links {links}"
    head = f"links {stmt.graph.text}"
    if stmt.radius is not None:
        head += f" {format_value(stmt.radius)}"
    return _join(head, _params(stmt.params))


def _tolerance(tol: ast.Tolerance | None) -> str:
    if tol is None:
        return ""
    return f" +- {format_value(tol.value)}{'%' if tol.percent else ''}"


def format_phase(phase: ast.Phase) -> str:
    text = f"phase {phase.name}: " if phase.name is not None else ""
    text += format_body(phase.body) + _options(phase.dwell, phase.final)
    if isinstance(phase.exit, ast.Until):
        text += f" until {format_guard(phase.exit.guard)}"
    elif isinstance(phase.exit, ast.For):
        text += f" for {format_value(phase.exit.duration)}"
    return text


def format_body(body: ast.Body) -> str:
    if isinstance(body, ast.Term):
        return _join(body.behaviour, _params(body.params))
    terms = ", ".join(format_body(t) for t in body.terms)
    return _join("blend", _params(body.params)) + f" of {terms}"


def format_guard(guard: ast.Guard) -> str:
    """A guard with the fewest parentheses that keep its shape (not > and > or)."""
    if isinstance(guard, ast.Event):
        return format_event(guard)
    if isinstance(guard, ast.NotG):
        inner = guard.part
        text = format_guard(inner)
        return f"not ({text})" if isinstance(inner, (ast.AllOf, ast.AnyOf)) else f"not {text}"
    if isinstance(guard, ast.AllOf):
        # An "or" inside "and" needs parentheses; so does a nested "and", to stay one node.
        return " and ".join(_wrap(p, (ast.AllOf, ast.AnyOf)) for p in guard.parts)
    return " or ".join(_wrap(p, (ast.AnyOf,)) for p in guard.parts)


def _wrap(guard: ast.Guard, kinds: tuple[type, ...]) -> str:
    text = format_guard(guard)
    return f"({text})" if isinstance(guard, kinds) else text


def format_event(ev: ast.Event) -> str:
    """An event in the canonical form its registration writes (``written``)."""
    from fctl.registry.events import get_event

    scope = "" if ev.scope == "self" else f"{ev.scope} "
    template = get_event(ev.kind).written
    fields = {"value": ev.value, "duration": ev.duration, "hysteresis": ev.hysteresis, "field": ev.field}
    for name, node in fields.items():
        if node is not None and name not in template.slots:
            raise ValueError(f"event {ev.kind!r} cannot be written with a {name}: {ev!r}")
    text = template.render({k: format_value(v) if v is not None else None for k, v in fields.items()})
    if text is None:
        raise ValueError(f"event {ev.kind!r} is missing a number its syntax needs: {ev!r}")
    return scope + text


def format_value(value: ast.Value) -> str:
    """A value as written in a mission (and as ``--set`` accepts it)."""
    if isinstance(value, ast.Quantity):
        return format_number(value.magnitude) + value.unit
    if isinstance(value, ast.Word):
        return value.text
    if isinstance(value, ast.Text):
        if '"' in value.text or "\n" in value.text:
            raise ValueError(f"text cannot hold a quote or a newline: {value.text!r}")
        return f'"{value.text}"'
    if isinstance(value, ast.Point):
        return "(" + ", ".join(format_value(q) for q in value.items) + ")"
    if isinstance(value, ast.Interval):
        return f"{format_value(value.low)}..{format_value(value.high)}"
    if isinstance(value, ast.RampValue):
        return f"{format_value(value.start)} -> {format_value(value.end)} over {format_value(value.over)}"
    if isinstance(value, ast.Expression):
        from fctl.scenario.timefn import format_expr

        return format_expr(value.fn)
    raise ValueError(f"not a value: {value!r}")


def format_number(x: float) -> str:
    """The shortest text that reads back as ``x``: 25, 0.8, 1e-05."""
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def _ref(text: str) -> str:
    return text if _NAME.fullmatch(text) else format_value(ast.Text(text))


def _placement(p: ast.Placement) -> str:
    if isinstance(p, ast.Layout):
        return _join(p.shape, _params(p.params))
    if isinstance(p, ast.PoseList):
        return "at " + ", ".join(format_value(q) for q in p.poses)
    return "starts " + ", ".join(w.text for w in p.names)


def _sweep_item(item: ast.SweepParam | ast.SweepSeeds) -> str:
    values = item.values
    if isinstance(values, ast.SweepRange):
        text = f"{format_value(values.low)}..{format_value(values.high)}"
        if values.step is not None:
            text += f" step {format_value(values.step)}"
    else:
        text = ", ".join(format_value(v) for v in values.values)
    if isinstance(item, ast.SweepSeeds):
        return f"seeds {text}"
    return f"{item.name} in {text}"


def _params(params: tuple[ast.Param, ...]) -> str:
    return " ".join(f"{p.name}={format_value(p.value)}" for p in params)


def _options(dwell: ast.Quantity | None, final: bool) -> str:
    return _opt(" dwell ", dwell) + (" final" if final else "")


def _opt(prefix: str, value: ast.Quantity | None) -> str:
    return "" if value is None else prefix + format_value(value)


def _join(head: str, tail: str) -> str:
    return f"{head} {tail}" if tail else head
