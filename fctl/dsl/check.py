"""Static checks of a parsed mission: names, units, ranges, structure, and the paper's limits.

``check_mission(mission)`` returns every ``Diagnostic`` it finds, errors and warnings, sorted
by position; it never raises for a user's mistake. Given the loaded world and robot profile
(the compiler passes them) it also checks the team's start poses against obstacles and each
other. This module checks the setting (team, leader, sensors, settings, expectations, sweeps);
``fctl.dsl.check_modes`` checks modes, transitions and guards.

Codes: ``syntax`` (a value that parses but cannot mean anything), ``unknown-name``,
``duplicate``, ``unit``, ``range``, ``team``, ``placement``, ``leader``, ``structure``,
``unreachable``, ``no-exit``, ``never-fires``, ``guard-range``, ``theorem``, ``chatter``, ``zeno``,
``expect``, ``sweep``; ``links`` and ``sensor`` for the interaction graph and the sensors its
laws read (``fctl.dsl.check_links``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fctl.choices import PHYSICS
from fctl.dsl import ast
from fctl.dsl.diagnostics import Diagnostic, Reporter, suggest
from fctl.dsl.per_robot import per_robot
from fctl.dsl.schema import (
    COUNT_METRICS,
    DEFAULT_LEADER,
    DEFAULT_TEAM_SIZE,
    FAMILY_METRICS,
    FOLLOWS_SPECS,
    LAYOUT_SPECS,
    LEADER_SPECS,
    METRICS,
    RELATIVE_ONLY,
    SECTION_SPECS,
    SETTING_ALIASES,
    SETTING_SPECS,
    WAYPOINT_SPECS,
    Spec,
)
from fctl.dsl.structure import (
    all_of,
    leader_schedule,
    modes_of,
    section_params,
    sensor_field_dims,
    setting,
    terms_of,
)
from fctl.dsl.values import Converted, ValueProblem, convert, integer, number, point, real
from fctl.scenario import timefn
from fctl.scenario.spec import (
    NeighbourSensor,
    ObstacleSensor,
    Scenario,
    Timing,
    simulator_problem,
    timing_problem,
)

# A mission's name becomes the folder of its runs: keep it to characters that are safe there.
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")


@dataclass
class Segment:
    """The leader's (v, omega) from time ``t`` on; ``node`` is the statement that set it."""

    t: float
    v: float
    omega: float
    node: ast.Node


@dataclass
class Context:
    """What the checks of modes and guards need to know about the setting."""

    team_size: int | None = DEFAULT_TEAM_SIZE
    duration: float = Scenario.duration  # the dataclass default
    obstacle_range: float = ObstacleSensor().range
    neighbour_range: float = NeighbourSensor().range
    neighbour_fov: float = NeighbourSensor().fov
    obstacle_enabled: bool = True
    default_dwell: float = 0.0
    segments: list[Segment] = field(default_factory=list)
    waypoints: int | None = None  # number of leader waypoints; None: not a waypoint leader
    # A leader driven by functions of t: (setting, time, value, node) of its largest |v|, |omega|.
    leader_peaks: list[tuple[str, float | None, float, ast.Node]] = field(default_factory=list)
    # The dimension of every field of the mission's sensor instances (``gps.x``: ``length``).
    sensor_fields: dict[str, str] = field(default_factory=dict)


def check_mission(
    mission: ast.Mission,
    *,
    world: Any = None,
    robot: Any = None,
    profiles: Mapping[str, Any] | None = None,
) -> list[Diagnostic]:
    """Every diagnostic of ``mission``; ``world`` and ``robot`` enable the placement checks
    (``profiles``: the loaded profiles of ``robots N: profile REF``, by REF)."""
    from fctl.dsl.check_links import check_graph, check_link_laws, check_link_statements
    from fctl.dsl.check_modes import check_modes
    from fctl.dsl.check_sensors import check_pair_sensors

    r = Reporter(mission)
    ctx = Context()
    _check_singletons(mission, r)
    _check_settings(mission, r, ctx)
    _check_sections(mission, r, ctx)
    _check_team(mission, r, ctx)
    check_pair_sensors(mission, r, ctx.team_size)
    check_link_statements(mission, r, ctx)
    own = per_robot(mission, ctx.team_size, r)
    _check_leader(mission, r, ctx)
    check_modes(mission, r, ctx)
    check_link_laws(mission, r)
    _check_expectations(mission, r, ctx)
    _check_sweeps(mission, r)
    if not r.errors:
        from fctl.dsl.check_team import check_formation, check_leader_limits, check_world_extent

        check_formation(mission, r, ctx)
        if robot is not None:
            # The leader's own profile and limits where it has them (a mixed team).
            ref = own.profiles.get(0)
            leader = (profiles or {}).get(ref[0], robot) if ref is not None else robot
            check_leader_limits(mission, r, ctx, leader, own.section("limits", 0))
        check_world_extent(mission, r, world)
        check_graph(mission, r, ctx, world)
    if world is not None:
        _check_obstacle_expectations(mission, r, world)
    if robot is not None:
        from fctl.dsl.check_drives import check_commands

        _check_spacing(mission, r, robot, _pair_reach(mission, r, ctx, robot, profiles))
        _check_limits(mission, r, robot)
        check_commands(mission, r, ctx, robot, profiles)
    if world is not None and robot is not None and not r.errors:
        from fctl.dsl.placement import check_placement

        check_placement(mission, r, world, robot, profiles)
    here = mission.path
    return sorted(r.found, key=lambda d: (d.span.path != here, d.span.line, d.span.column))


def check_params(
    r: Reporter,
    params: tuple[ast.Param, ...] | list[ast.Param],
    table: Mapping[str, Spec],
    owner: str,
    elsewhere: Mapping[str, str] | None = None,
) -> dict[str, Converted]:
    """Check ``name=value`` settings against a table; the converted values of the good ones."""
    seen: dict[str, ast.Param] = {}
    out: dict[str, Converted] = {}
    for p in params:
        if p.name in seen:
            first = seen[p.name].span
            r.error(
                "duplicate", f"{owner} {p.name} is set twice", p, hint=f"first at line {first.line}"
            )
            continue
        seen[p.name] = p
        if p.name not in table:
            hint = suggest(p.name, table)
            if hint is None and elsewhere and p.name in elsewhere:
                hint = f"{p.name} is a parameter of {elsewhere[p.name]}"
            if hint is None:
                hint = "parameters: " + ", ".join(table)
            r.error("unknown-name", f"{owner} has no parameter {p.name!r}", p, hint=hint)
            continue
        value = value_or_none(r, convert, f"{owner} {p.name}", p.value, table[p.name])
        if value is not None:
            out[p.name] = value
    return out


def value_or_none(r: Reporter, convert_fn: Any, what: str, node: ast.Node, *args: Any) -> Any:
    """Run a converter; report its problem as ``what ...`` and return None."""
    try:
        return convert_fn(node, *args)
    except ValueProblem as problem:
        r.error(problem.code, f"{what} {problem.message}", problem.node, hint=problem.hint)
        return None


# ---- the setting ----------------------------------------------------------------------------


def _check_singletons(mission: ast.Mission, r: Reporter) -> None:
    kinds: dict[str, ast.Node] = {}
    for stmt in mission.statements:
        key = {
            ast.MissionName: "mission",
            ast.WorldRef: "world",
            ast.RobotRef: "robot",
            ast.TeamStmt: "team",
            ast.LeaderAvoids: "leader avoids",
            ast.LeaderWaypoints: "leader waypoints",
            ast.LeaderNone: "leader none",
            ast.LinksStmt: "links",
            ast.ShapeStmt: "shape",
        }.get(type(stmt))
        if isinstance(stmt, ast.Setting):
            key = SETTING_ALIASES.get(stmt.name, stmt.name).replace("_", " ")
        if key is None:
            continue
        if key in kinds:
            first = kinds[key].span.line
            r.error("duplicate", f"'{key}' is given twice", stmt, hint=f"first at line {first}")
        else:
            kinds[key] = stmt
    name = next((s for s in mission.statements if isinstance(s, ast.MissionName)), None)
    if name is not None and (not _SAFE_NAME.fullmatch(name.name) or name.name in (".", "..")):
        r.error(
            "syntax",
            f"mission name {name.name!r} cannot name a folder of runs",
            name,
            hint="use letters, digits, '_', '-' and '.', at most 100 characters",
        )


def _check_settings(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    values: dict[str, Any] = {}
    for stmt in all_of(mission, ast.Setting):
        word = stmt.name.replace("_", " ")
        value = value_or_none(r, convert, word, stmt.value, SETTING_SPECS[stmt.name])
        if stmt.name == "duration" and value is not None:
            ctx.duration = real(value)
        values[SETTING_ALIASES.get(stmt.name, stmt.name)] = value
    _check_simulator(mission, r, values)


def _check_simulator(mission: ast.Mission, r: Reporter, values: Mapping[str, Any]) -> None:
    """The native simulator runs kinematic missions only (physics is PyBullet's)."""
    stmt = setting(mission, "simulator")
    simulator, dynamics = values.get("simulator"), values.get("dynamics")
    if stmt is None or simulator is None:
        return
    problem = simulator_problem(simulator, dynamics or PHYSICS)
    if problem is not None:
        r.error("range", f"simulator {problem}", stmt, hint="add `dynamics kinematic`, or remove `simulator native` to run it in PyBullet")


def _check_sections(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    checked: dict[str, Mapping[str, object]] = {}
    for section, table in SECTION_SPECS.items():
        values = check_params(r, section_params(mission, section), table, section)
        checked[section] = values
        if section == "obstacle":
            ctx.obstacle_range = real(values.get("range", ctx.obstacle_range))
            ctx.obstacle_enabled = bool(values.get("enabled", True))
        if section == "neighbour":
            ctx.neighbour_range = real(values.get("range", ctx.neighbour_range))
            ctx.neighbour_fov = real(values.get("fov", ctx.neighbour_fov))
        if section == "switching":
            ctx.default_dwell = real(values.get("dwell", 0.0))
    from fctl.dsl.check_sensors import check_sensors

    _check_rates_divide(mission, r, checked, check_sensors(mission, r))
    ctx.sensor_fields = sensor_field_dims(mission)
    _check_timing(mission, r, checked, ctx)


def _check_timing(
    mission: ast.Mission, r: Reporter, checked: Mapping[str, Mapping[str, object]], ctx: Context
) -> None:
    """Whole control ticks over the duration, a bounded number of physics steps per tick."""
    timing = Timing()
    control = checked["rates"].get("control", timing.control_rate)
    physics = checked["rates"].get("physics", timing.physics_rate)
    if not isinstance(control, float) or not isinstance(physics, float):
        return
    problem = timing_problem(ctx.duration, control, physics)
    if problem is None:
        return
    key, message = problem
    node: ast.Node | None = None
    if key == "duration":
        node = next((s for s in all_of(mission, ast.Setting) if s.name == "duration"), None)
    if node is None:
        wanted = "physics" if key == "rates.physics" else "control"
        node = next((p for p in section_params(mission, "rates") if p.name == wanted), None)
    r.error("range", f"{key} {message}", node if node is not None else mission)


def _check_rates_divide(
    mission: ast.Mission,
    r: Reporter,
    checked: Mapping[str, Mapping[str, object]],
    instances: Mapping[str, tuple[float, ast.Param]],
) -> None:
    """Sensors, logging and checks run every k-th control tick: warn where a rate is rounded.

    A rate that is not written is implied: a sensor's is the control rate (it samples every
    tick), the log's and the checks' are Timing's defaults, which a raised control rate may
    not divide; those are stated at the control rate that made them differ. ``instances``: the
    written rates of the registered sensors' instances.
    """
    timing = Timing()
    control = checked["rates"].get("control", timing.control_rate)
    if not isinstance(control, float) or control <= 0:
        return
    implied = {"log": timing.log_rate, "check": timing.check_rate}
    control_node = next((p for p in section_params(mission, "rates") if p.name == "control"), mission)
    for section, key in (("neighbour", "rate"), ("obstacle", "rate"), ("rates", "log"), ("rates", "check")):
        rate = checked[section].get(key)
        node: ast.Node
        if rate is None and section == "rates":
            rate = implied[key]
            node = control_node
            what = f"{section} {key} is not written: its default {rate:g} Hz"
        elif isinstance(rate, float):
            node = next(p for p in section_params(mission, section) if p.name == key)
            what = f"{section} {key}={rate:g} Hz"
        else:
            continue  # a sensor's unwritten rate is the control rate: it divides
        if isinstance(rate, float) and rate > 0:
            _warn_rounded_rate(r, what, rate, control, node, f"'{section} {key}=...'")
    for name, (rate, param) in instances.items():
        _warn_rounded_rate(r, f"sensor {name} rate={rate:g} Hz", rate, control, param, f"rate=... in 'sensor {name}'")


def _warn_rounded_rate(r: Reporter, what: str, rate: float, control: float, node: ast.Node, write: str) -> None:
    ratio = control / rate
    if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
        every = max(1, round(ratio))
        r.warning(
            "rate",
            f"{what} is not the control rate ({control:g} Hz) divided by a "
            f"whole number; it runs every {every} control ticks, at {control / every:g} Hz",
            node,
            hint=f"write {write} with a divisor of {control:g} Hz",
        )


def _check_team(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    size: int | None = DEFAULT_TEAM_SIZE
    if team is not None:
        listed = None
        p = team.placement
        if isinstance(p, ast.PoseList):
            listed = len(p.poses)
            for pose in p.poses:
                value_or_none(r, point, "a start pose", pose, True)
        elif isinstance(p, ast.StartList):
            listed = len(p.names)
            names = [w.text for w in p.names]
            for w in p.names:
                if names.count(w.text) > 1:
                    r.error("team", f"start {w.text!r} is used twice", w)
                    break
        elif isinstance(p, ast.Layout):
            values = check_params(r, p.params, LAYOUT_SPECS, p.shape)
            if "columns" in values and p.shape != "grid":
                node = next(q for q in p.params if q.name == "columns")
                r.error("team", f"columns applies to a grid, not a {p.shape}", node)
            for only in ("size", "head_beta0"):
                if only in values and p.shape != "platoons":
                    node = next(q for q in p.params if q.name == only)
                    r.error("team", f"{only} applies to platoons, not a {p.shape}", node)
            for only in RELATIVE_ONLY:
                if only in values and p.shape != "relative":
                    node = next(q for q in p.params if q.name == only)
                    r.error("team", f"{only} applies to a relative layout, not a {p.shape}", node)
            if p.shape == "relative" and "spacing" in values:
                node = next(q for q in p.params if q.name == "spacing")
                r.error(
                    "team",
                    "a relative layout places each follower at d from its target, not by spacing",
                    node,
                    hint="write d=...",
                )
            head = values.get("head_beta0")
            if isinstance(head, float) and not 0.0 < abs(head) < math.pi / 2:
                node = next(q for q in p.params if q.name == "head_beta0")
                r.error(
                    "team",
                    "platoon heads track each other serially: head_beta0 must lie in (0, 90deg) in magnitude",
                    node,
                )
        if team.count is not None:
            size = value_or_none(r, integer, "the robot count", team.count, "team")
            if size is not None and listed is not None and listed != size:
                r.error(
                    "team",
                    f"team {size} lists {listed} start poses",
                    team,
                    hint="give one pose per robot",
                )
        else:
            size = listed if listed is not None else DEFAULT_TEAM_SIZE
    ctx.team_size = size
    _check_follows(mission, r, size)
    from fctl.dsl.placement import check_starts

    check_starts(mission, r, size)


def _check_follows(mission: ast.Mission, r: Reporter, n: int | None) -> None:
    targets = list(range(-1, (n or 0) - 1))  # the chain: robot i follows robot i - 1
    claimed: dict[int, ast.Link] = {}
    for stmt in all_of(mission, ast.FollowsStmt):
        check_params(r, stmt.params, FOLLOWS_SPECS, "follows")
        for link in stmt.links:
            f = value_or_none(r, integer, "a robot number", link.follower, "robot")
            t = value_or_none(r, integer, "a robot number", link.target, "robot")
            if f is None or t is None or n is None:
                continue
            if f > n or t > n:
                r.error("team", f"robot {max(f, t)} does not exist: the team has {n} robots", link)
            elif f == 1:
                r.error("team", "robot 1 is the leader; it follows no one", link)
            elif f == t:
                r.error("team", f"robot {f} cannot follow itself", link)
            elif f in claimed:
                r.error(
                    "duplicate",
                    f"robot {f} is given two targets",
                    link,
                    hint=f"first at line {claimed[f].span.line}",
                )
            else:
                claimed[f] = link
                targets[f - 1] = t - 1
    # Every follower must reach the leader: the formation graph is a tree rooted at robot 1.
    for f, link in claimed.items():
        seen, j = set(), f - 1
        while j >= 0 and j not in seen:
            seen.add(j)
            j = targets[j]
        if j >= 0:
            r.error(
                "team",
                f"robot {f} is on a cycle of the formation graph",
                link,
                hint="every chain of 'follows' must end at robot 1",
            )
            break


def _check_leader_set_once(
    r: Reporter, base_params: list[ast.Param], ats: list[ast.LeaderAt]
) -> None:
    """A leader value given twice for the start would silently keep only one of them."""
    first: dict[str, ast.Param] = {}
    at_zero: list[ast.Param] = []
    for stmt in ats:
        try:
            if number(stmt.time, "time") == 0.0:
                at_zero.extend(stmt.params)
        except ValueProblem:
            continue  # reported by the range check
    for p in [*base_params, *at_zero]:
        if p.name in first:
            r.error(
                "duplicate",
                f"the leader's {p.name} at 0 s is given twice",
                p,
                hint=f"first at line {first[p.name].span.line}; keep one",
            )
        else:
            first[p.name] = p


def _check_leader(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    sets = all_of(mission, ast.LeaderSet)
    ats = all_of(mission, ast.LeaderAt)
    wps = all_of(mission, ast.LeaderWaypoints)
    before = len(r.errors)
    base_params = [p for s in sets for p in s.params]
    check_params(r, base_params, LEADER_SPECS, "leader", elsewhere=_WAYPOINT_ELSEWHERE)
    _check_leader_set_once(r, base_params, ats)
    times: dict[float, ast.Node] = {}
    for stmt in ats:
        t = value_or_none(r, number, "leader at", stmt.time, "time", "nonnegative")
        check_params(r, stmt.params, LEADER_SPECS, "leader at")
        if t is None:
            continue
        if t in times:
            first = times[t].span.line
            message = f"the leader's schedule has two segments at {t:g} s"
            r.error("duplicate", message, stmt, hint=f"first at line {first}")
        times[t] = stmt
    if wps:
        wp = wps[0]
        for pt in wp.points:
            value_or_none(r, point, "a waypoint", pt, False)
        check_params(r, wp.params, WAYPOINT_SPECS, "leader waypoints", elsewhere=_LEADER_ELSEWHERE)
        for other in [*sets, *ats]:
            r.error(
                "leader",
                "a leader that drives through waypoints has no v/omega settings or schedule",
                other,
                hint="set its speed with 'leader waypoints ... speed=0.1'",
            )
        ctx.waypoints = len(wp.points)
    elif time_functions(base_params):
        _check_time_reference(mission, r, ctx, sets, ats, before)
    elif len(r.errors) == before:
        ctx.segments = [
            Segment(t, v, omega, node) for t, v, omega, node in leader_schedule(mission)
        ]


def time_functions(params: list[ast.Param]) -> dict[str, ast.Expression]:
    """The leader settings written as functions of t, by name."""
    return {
        p.name: p.value
        for p in params
        if isinstance(p.value, ast.Expression) and timefn.uses_time(p.value.fn)
    }


def leader_functions(mission: ast.Mission) -> tuple[timefn.Expr, timefn.Expr] | None:
    """The leader's (v, omega) as functions of t, or None for a constant or scheduled leader.

    A setting not written as a function is its number (default: ``DEFAULT_LEADER``).
    """
    params = [p for s in all_of(mission, ast.LeaderSet) for p in s.params]
    if not time_functions(params):
        return None
    fns: dict[str, timefn.Expr] = {
        name: timefn.Num(x, repr(x)) for name, x in zip(("v", "omega"), DEFAULT_LEADER, strict=True)
    }
    for p in params:
        value = convert(p.value, LEADER_SPECS[p.name])
        fns[p.name] = value if isinstance(value, TIME_FN_TYPES) else timefn.Num(real(value), "")
    return fns["v"], fns["omega"]


TIME_FN_TYPES = (timefn.Num, timefn.Time, timefn.Neg, timefn.BinOp, timefn.Compare, timefn.Call)


def _check_time_reference(
    mission: ast.Mission,
    r: Reporter,
    ctx: Context,
    sets: list[ast.LeaderSet],
    ats: list[ast.LeaderAt],
    before: int,
) -> None:
    """A leader driven by functions of t: no schedule beside it, finite at every control tick.

    The segments the theorem checks read are the function sampled at every control tick, one
    segment each time the signs of (v, omega) change.
    """
    for stmt in ats:
        r.error(
            "leader",
            "a leader whose v or omega is a function of t has no 'leader at' schedule",
            stmt,
            hint="write the pieces in the function: omega=if(t < 25s, 0, 0.02)",
        )
    if len(r.errors) != before:
        return
    fns = leader_functions(mission)
    assert fns is not None  # the caller found a function of t
    times = _tick_times(mission, ctx.duration)
    v = np.asarray(timefn.evaluate(fns[0], times))
    omega = np.asarray(timefn.evaluate(fns[1], times))
    written = time_functions([p for s in sets for p in s.params])
    for name, values in (("v", v), ("omega", omega)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size and name in written:
            r.error(
                "range",
                f"the leader's {name} is not a finite number at t={times[bad[0]]:g} s",
                written[name],
                hint="sqrt of a negative number, or a division by zero",
            )
    if len(r.errors) != before:
        return
    node: ast.Node = sets[0]
    for name, values in (("v", v), ("omega", omega)):
        peak = int(np.argmax(np.abs(values)))
        where = written.get(name) or next((p for p in sets[0].params if p.name == name), node)
        ctx.leader_peaks.append((name, float(times[peak]), float(values[peak]), where))
    sign = np.stack([np.sign(v), np.sign(omega)], axis=1)
    changes = np.flatnonzero(np.any(sign[1:] != sign[:-1], axis=1)) + 1
    ctx.segments = [
        Segment(float(times[i]), float(v[i]), float(omega[i]), node) for i in [0, *changes]
    ]


def _tick_times(mission: ast.Mission, duration: float) -> Any:
    """The control ticks of the mission, 0 to its duration (at most a million samples)."""
    rate = Timing().control_rate
    for p in section_params(mission, "rates"):
        if p.name == "control" and isinstance(p.value, ast.Quantity):
            try:
                rate = number(p.value, "rate", "positive")
            except ValueProblem:
                pass  # reported by the section's check
    count = min(int(round(duration * rate)) + 1, 1_000_000)
    return np.linspace(0.0, duration, max(count, 2))


_WAYPOINT_ELSEWHERE = {name: "leader waypoints" for name in WAYPOINT_SPECS}
_LEADER_ELSEWHERE = {name: "leader" for name in LEADER_SPECS}


def _check_limits(mission: ast.Mission, r: Reporter, robot: Any) -> None:
    for p in section_params(mission, "limits"):
        if p.name in SECTION_SPECS["limits"] and not hasattr(robot, p.name):
            r.error("unknown-name", f"the robot profile has no limit {p.name!r}", p)


def _pair_reach(
    mission: ast.Mission, r: Reporter, ctx: Context, robot: Any, profiles: Mapping[str, Any] | None
) -> float | None:
    """A mixed team's largest sum of a follower's and its target's radii; None otherwise."""
    if not profiles or r.errors or ctx.team_size is None:
        return None
    from fctl.dsl.placement import formation_targets, robot_radii

    n = ctx.team_size
    radii = robot_radii(mission, n, robot, profiles)
    sums = [radii[i] + radii[t] for i, t in enumerate(formation_targets(mission, n)) if t >= 0]
    return float(max(sums)) if sums else None


def _check_spacing(mission: ast.Mission, r: Reporter, robot: Any, reach: float | None = None) -> None:
    radius = float(getattr(robot, "radius", 0.0))
    # A mixed team: the largest follower-plus-target footprint instead of two robot radii.
    need, what = (2.0 * radius, "two robot radii") if reach is None else (reach, "a follower's and its target's radii")
    for mode in modes_of(mission):
        for term in terms_of(mode.body):
            for p in term.params:
                if p.name != "d0" or not isinstance(p.value, ast.Quantity):
                    continue
                try:
                    d0 = number(p.value, "length")
                except ValueProblem:
                    continue
                if 0.0 < d0 < need:
                    r.warning(
                        "range",
                        f"d0={d0:g} m is less than {what} ({need:g} m): followers would touch their targets",
                        p,
                    )


# ---- expectations and sweeps ----------------------------------------------------------------


def _check_expectations(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    from fctl.dsl.check_modes import resolve_mode_name

    linked = any(isinstance(s, ast.LinksStmt) for s in mission.statements)
    for stmt in mission.statements:
        if isinstance(stmt, ast.ExpectDecay):
            _check_decay(stmt, r, ctx, linked)
        elif isinstance(stmt, ast.ExpectCompare):
            dim, qualified = METRICS[stmt.metric]
            what = f"expect {stmt.metric.replace('_', ' ')}"
            if isinstance(stmt.value, ast.Expression):
                _check_bound_function(stmt, what, r, ctx)
            elif stmt.metric in COUNT_METRICS:
                value_or_none(r, integer, what, stmt.value, "any")
                if stmt.value.magnitude < 0:
                    r.error("range", f"{what}: a count is never negative", stmt.value)
            else:
                # A scale change is signed: the formation may shrink.
                rule = "any" if stmt.metric == "scale_change" else "nonnegative"
                value_or_none(r, number, what, stmt.value, dim, rule)
            _check_family(stmt, what, r, ctx, linked)
            _check_tolerance(r, stmt.tolerance, dim, what, stmt.op == "==")
            if stmt.until is not None:
                if stmt.metric not in _WINDOW_METRICS:
                    r.error(
                        "expect",
                        f"{what} counts over the whole run or 'after T': it takes no 'over' window",
                        stmt.until,
                        hint="'over T1..T2' applies to error, rms error and min distance",
                    )
                _check_window(r, stmt.after, stmt.until, ctx)
            if not qualified and (stmt.robot is not None or stmt.after is not None):
                r.error(
                    "expect",
                    f"{what} is one number for the whole run: it takes no 'of robot' or 'after'",
                    stmt,
                )
            if stmt.metric not in FAMILY_METRICS or stmt.metric == "displacement_error":
                _check_robot(r, stmt.robot, ctx, leader_ok=stmt.metric not in ("error", "rms_error", "lost"))
            if stmt.after is not None and stmt.until is None:
                after = value_or_none(r, number, "after", stmt.after, "time", "nonnegative")
                if after is not None and after >= ctx.duration:
                    r.warning(
                        "expect",
                        f"after {after:g} s: the mission ends at {ctx.duration:g} s, nothing is left to check",
                        stmt.after,
                    )
        elif isinstance(stmt, ast.ExpectMode):
            resolve_mode_name(mission, stmt.mode, r, stmt)
            at = value_or_none(r, number, "expect mode ... at", stmt.at, "time", "nonnegative")
            if at is not None and at > ctx.duration:
                r.warning("expect", f"at {at:g} s: the mission ends at {ctx.duration:g} s", stmt.at)
            _check_robot(r, stmt.robot, ctx, leader_ok=True)


def _check_obstacle_expectations(mission: ast.Mission, r: Reporter, world: Any) -> None:
    """``expect min obstacle distance`` in a world without obstacles: the run has nothing to
    measure and fails it as vacuous (``fctl.expect``); say so before the run."""
    if world.obstacle_count:
        return
    for stmt in mission.statements:
        if isinstance(stmt, ast.ExpectCompare) and stmt.metric == "min_obstacle_distance":
            r.warning(
                "expect",
                f"world {world.name!r} has no obstacles: 'expect min obstacle distance' has nothing "
                "to measure, and the run fails it as vacuous",
                stmt,
                hint="use a world with obstacles, or remove the expectation",
            )


# Metrics that are samples over time, so a window T1..T2 means something.
_WINDOW_METRICS = ("error", "rms_error", "min_distance", *FAMILY_METRICS)
# Metrics with a decay rate: those that converge to 0.
_DECAY_METRICS = ("error", "displacement_error", "distance_error", "bearing_error", "laplacian_mode")


def _check_family(stmt: ast.ExpectCompare | ast.ExpectDecay, what: str, r: Reporter, ctx: Context, linked: bool) -> None:
    """A family measure needs the mission's links; one of the team or of its links has no
    robot; a Laplacian mode is 1..N."""
    if stmt.metric in FAMILY_METRICS and not linked:
        r.error(
            "expect",
            f"{what} measures the formation over the interaction graph, and the mission has no links",
            stmt,
            hint="give the graph and the target: links ring, shape at (x, y), ... (docs/language.md)",
        )
        return
    if stmt.metric in FAMILY_METRICS and stmt.metric != "displacement_error" and stmt.robot is not None:
        r.error(
            "expect",
            f"{what} is one number for the team at each tick: it takes no 'of robot'",
            stmt.robot,
            hint="'of robot N' applies to error, rms error, displacement error and the counts",
        )
    if stmt.index is None:
        return
    index = value_or_none(r, integer, "laplacian mode", stmt.index, "any")
    if index is not None and not 1 <= index <= (ctx.team_size or index):
        team = f"the team's {ctx.team_size} robots have at most {ctx.team_size}" if ctx.team_size else "modes count from 1"
        r.error(
            "range",
            f"laplacian mode {index}: {team}",
            stmt.index,
            hint="mode 1 is eigenvalue 0, then each distinct eigenvalue ascending (fctl theory MISSION)",
        )


def _check_decay(stmt: ast.ExpectDecay, r: Reporter, ctx: Context, linked: bool) -> None:
    what = f"expect {stmt.metric.replace('_', ' ')} decays"
    if stmt.metric not in _DECAY_METRICS:
        r.error(
            "expect",
            f"{what}: only the errors and the Laplacian modes have a decay rate",
            stmt,
            hint="expect error decays at rate 0.5 +- 5% over 2s..20s",
        )
    _check_family(stmt, what, r, ctx, linked)
    rate: float | None
    if isinstance(stmt.rate, ast.Expression):
        rate = _constant(stmt.rate, f"{what} at rate", r)
    else:
        rate = value_or_none(r, number, f"{what} at rate", stmt.rate, "rate")
    if rate is not None and not rate > 0.0:
        r.error(
            "range",
            f"{what}: the rate must be positive (1/s), got {rate:g}",
            stmt.rate,
            hint="a fitted rate lambda of error ~ exp(-lambda t); a growing error has none",
        )
    if stmt.tolerance is None:
        r.error(
            "expect",
            f"{what}: a fitted rate needs a tolerance",
            stmt,
            hint="write e.g. 'rate 0.5 +- 5%' or 'rate 0.5 +- 0.02'",
        )
    _check_tolerance(r, stmt.tolerance, "rate", what, True)
    _check_window(r, stmt.start, stmt.end, ctx)
    _check_robot(r, stmt.robot, ctx, leader_ok=stmt.metric in FAMILY_METRICS)


def _constant(value: ast.Expression, what: str, r: Reporter) -> float | None:
    """The value of an expression that must not depend on t, or None (reported)."""
    if timefn.uses_time(value.fn):
        r.error("expect", f"{what}: a number is wanted here, not a function of t", value)
        return None
    x = float(timefn.evaluate(value.fn, 0.0))
    if not math.isfinite(x):
        r.error("range", f"{what}: the expression is not a finite number", value)
        return None
    return x


def _check_bound_function(stmt: ast.ExpectCompare, what: str, r: Reporter, ctx: Context) -> None:
    assert isinstance(stmt.value, ast.Expression)
    fn = stmt.value.fn
    if not timefn.uses_time(fn):
        value = _constant(stmt.value, what, r)
        if value is not None and stmt.metric in COUNT_METRICS:
            r.error("expect", f"{what}: a count is compared with a whole number", stmt.value)
        return
    if stmt.metric not in ("error", *FAMILY_METRICS):
        r.error(
            "expect",
            f"{what} is one number, not a signal: its bound cannot depend on t",
            stmt.value,
            hint="a bound that is a function of t applies to 'error' (of robot N) and the families' measures",
        )
        return
    start = number(stmt.after, "time") if stmt.after is not None else 0.0
    end = number(stmt.until, "time") if stmt.until is not None else ctx.duration
    times = np.linspace(start, max(start, end), 1001)
    values = np.asarray(timefn.evaluate(fn, times))
    if not np.all(np.isfinite(values)):
        at = float(times[np.argmax(~np.isfinite(values))])
        r.error("range", f"{what}: the bound is not a finite number at t={at:g} s", stmt.value)


def _check_tolerance(
    r: Reporter, tol: ast.Tolerance | None, dim: str, what: str, allowed: bool
) -> None:
    if tol is None:
        return
    if not allowed:
        r.error(
            "expect",
            f"{what}: '+-' is the tolerance of '==' or of a rate",
            tol,
            hint="a bound with <, <=, >, >= is its own margin: move the number instead",
        )
        return
    if tol.percent:
        x = value_or_none(r, number, f"{what}: the tolerance", tol.value, "none", "nonnegative")
        if x is not None and x >= 100.0:
            r.error("range", f"{what}: a relative tolerance is below 100%, got {x:g}%", tol)
    else:
        value_or_none(r, number, f"{what}: the tolerance", tol.value, dim, "nonnegative")


def _check_window(r: Reporter, start_q: ast.Quantity | None, end_q: ast.Quantity, ctx: Context) -> None:
    start = 0.0
    if start_q is not None:
        start = value_or_none(r, number, "the window's start", start_q, "time", "nonnegative")
    end = value_or_none(r, number, "the window's end", end_q, "time", "nonnegative")
    if start is None or end is None:
        return
    if not end > start:
        r.error(
            "expect",
            f"the window {start:g}..{end:g} s is empty: its end must come after its start",
            end_q,
        )
    elif end > ctx.duration:
        r.warning(
            "expect",
            f"the window ends at {end:g} s, after the mission's end ({ctx.duration:g} s): "
            "the clause will not be evaluated",
            end_q,
        )


def _check_robot(r: Reporter, q: ast.Quantity | None, ctx: Context, *, leader_ok: bool) -> None:
    if q is None:
        return
    robot = value_or_none(r, integer, "of robot", q, "robot")
    if robot is None:
        return
    if ctx.team_size is not None and robot > ctx.team_size:
        r.error("expect", f"robot {robot} does not exist: the team has {ctx.team_size} robots", q)
    elif robot == 1 and not leader_ok:
        r.error("expect", "robot 1 is the leader: it has no target to measure this for", q)


def _check_sweeps(mission: ast.Mission, r: Reporter) -> None:
    from fctl.dsl.overrides import SweepProblem, expand_values, override_names

    names = None
    seen: dict[str, ast.Node] = {}
    for stmt in all_of(mission, ast.SweepStmt):
        for item in stmt.items:
            key = "seeds" if isinstance(item, ast.SweepSeeds) else item.name
            if key in seen:
                r.error(
                    "duplicate",
                    f"sweep {key} is given twice",
                    item,
                    hint=f"first at line {seen[key].span.line}",
                )
                continue
            seen[key] = item
            try:
                values = expand_values(item.values, seeds=isinstance(item, ast.SweepSeeds))
            except SweepProblem as problem:
                r.error("sweep", f"sweep {key}: {problem.message}", problem.node, hint=problem.hint)
                continue
            if isinstance(item, ast.SweepParam):
                names = names if names is not None else override_names(mission)
                if item.name not in names:
                    hint = suggest(item.name, names) or "see docs/language.md, 'Overrides'"
                    r.error(
                        "unknown-name",
                        f"sweep: no parameter {item.name!r} in this mission",
                        item,
                        hint=hint,
                    )
            if not values:
                r.error("sweep", f"sweep {key} has no values", item)
