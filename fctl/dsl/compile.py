"""Mission -> ``CompiledMission``: the Scenario to simulate, its expectations, its sweep.

The steps, each with its own errors: parse (syntax, ``SourceError``), apply ``--set``
overrides (``ParameterError`` for unknown names), load the world and the robot profile
(located at the ``world``/``robot`` statement), check (every error of the file at once, as an
``ErrorGroup``), validate every value of every sweep the same way, then build. Building never
fails on a mission that checked clean.

Typical use::

    compiled = compile_mission(Path("missions/fig7.mission"), {"k": "0.7", "leader.omega": "0.02"})
    results = fctl.simulate(compiled.scenario)
    for name, values in compiled.sweep.parameters.items(): ...
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fctl.automaton import model
from fctl.choices import PYBULLET
from fctl.dsl import ast
from fctl.dsl.check import check_mission, leader_functions
from fctl.dsl.check_modes import event_numbers, resolve_mode_name
from fctl.dsl.diagnostics import Diagnostic, Reporter
from fctl.dsl.expectations import Bound, Complete, Decay, Expectation, ModeAt
from fctl.dsl.format import format_guard, format_statement, format_value
from fctl.dsl.links import mission_links
from fctl.dsl.overrides import (
    MAX_SWEEP_RUNS,
    Sweep,
    apply_overrides,
    apply_value,
    expand_values,
    sweep_of,
)
from fctl.dsl.parse import normalise, parse_mission, parse_value, raise_errors, read_mission
from fctl.dsl.per_robot import per_robot
from fctl.dsl.placement import formation_targets, platoon_tree, team_poses
from fctl.dsl.recover import with_intact_errors
from fctl.dsl.schema import (
    BLEND_SPECS,
    DEFAULT_ROBOT,
    DEFAULT_WORLD,
    METRICS,
    SECTION_SPECS,
    SETTING_ALIASES,
    SETTING_SPECS,
    WAYPOINT_SPECS,
    law_specs,
    sensor_specs,
)
from fctl.dsl.structure import (
    all_of,
    edges_of,
    first,
    leader_schedule,
    modes_of,
    section_params,
    sensor_field_dims,
    sensor_instances,
    setting,
    terms_of,
)
from fctl.dsl.uses import mission_sha256, user_code_inputs
from fctl.dsl.values import Converted, convert, integer, number, point
from fctl.errors import ConfigError, ErrorGroup, FctlError, ParameterError, SourceError
from fctl.registry.events import CompileContext
from fctl.registry.laws import LINK_VALUES, get_law
from fctl.registry.sensors import SensorSpec, Setting, get_sensor
from fctl.scenario import spec, timefn
from fctl.scenario.links import Links


@dataclass(frozen=True)
class CompiledMission:
    """Everything a run of one mission needs, and what its summary records."""

    name: str
    path: Path | None
    sha256: str
    scenario: spec.Scenario
    expectations: tuple[Expectation, ...]
    parameters: dict[str, Any]
    sweep: Sweep | None
    warnings: tuple[Diagnostic, ...] = ()
    mission: ast.Mission | None = field(default=None, repr=False)
    # The user's modules its used code imported, by path, with their sha256 when loaded.
    user_code: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Analysis:
    """A parsed mission with its overrides applied, what it loads, and every diagnostic."""

    mission: ast.Mission
    world: Any
    robot: Any
    diagnostics: tuple[Diagnostic, ...]
    overrides: Mapping[str, str] = field(default_factory=dict)
    base_dir: Path | None = None  # where relative paths (world, robot, use) start
    profiles: Mapping[str, Any] = field(default_factory=dict)  # per-robot profiles by reference

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]


def compile_mission(path: Path, overrides: Mapping[str, str] | None = None) -> CompiledMission:
    """Compile a mission file; raises a FctlError (SourceError, ErrorGroup, ParameterError)."""
    path = Path(path)
    text = read_mission(path)
    return compile_text(text, str(path), overrides, base_dir=path.parent, source=path)


def compile_text(
    text: str,
    path: str = "<mission>",
    overrides: Mapping[str, str] | None = None,
    *,
    base_dir: Path | None = None,
    source: Path | None = None,
) -> CompiledMission:
    """Compile mission text; ``base_dir`` is where relative world and robot paths start."""
    a = analyse(text, path, overrides, base_dir=base_dir)
    raise_errors([d.to_error() for d in a.errors])
    return build(a, text, source)


def analyse(
    text: str,
    path: str = "<mission>",
    overrides: Mapping[str, str] | None = None,
    *,
    base_dir: Path | None = None,
) -> Analysis:
    """Parse, override, load and check; raises only for syntax and override errors."""
    try:
        mission = parse_mission(text, path, base_dir=base_dir)
    except (SourceError, ErrorGroup) as err:
        # Report the errors of the statements that parsed beside the syntax errors.
        raise_errors(with_intact_errors(err, normalise(text), path))
        raise
    mission = apply_overrides(mission, dict(overrides or {}))
    r = Reporter(mission)
    world = _load(mission, r, "world", base_dir)
    robot = _load(mission, r, "robot", base_dir)
    profiles = _load_profiles(mission, r, base_dir)
    found = list(r.found) + check_mission(mission, world=world, robot=robot, profiles=profiles)
    if not any(d.severity == "error" for d in found):
        found += _check_sweep_values(mission, world, robot)
    return Analysis(mission, world, robot, tuple(found), dict(overrides or {}), base_dir, profiles)


def build(a: Analysis, text: str, source: Path | None = None) -> CompiledMission:
    """The CompiledMission of an analysis without errors."""
    mission, world, robot = a.mission, a.world, a.robot
    name_stmt = next((s for s in mission.statements if isinstance(s, ast.MissionName)), None)
    if name_stmt is not None:
        name = name_stmt.name
    elif source is not None:
        name = source.stem
    else:
        name = "mission"
    scenario = _scenario(mission, world, robot, name, source, a.profiles)
    scenario.validate()  # a second opinion: checks passed, so this never fires
    sweep = sweep_of(mission, scenario.seed)
    return CompiledMission(
        name=name,
        path=source,
        sha256=mission_sha256(text, all_of(mission, ast.UseStmt), a.base_dir),
        user_code=user_code_inputs(all_of(mission, ast.UseStmt), a.base_dir),
        scenario=scenario,
        expectations=_expectations(mission),
        parameters={**_parameters(mission, scenario), "overrides": dict(a.overrides)},
        sweep=sweep,
        warnings=tuple(d for d in a.diagnostics if d.severity == "warning"),
        mission=mission,
    )


# ---- loading --------------------------------------------------------------------------------


def _load(mission: ast.Mission, r: Reporter, kind: str, base_dir: Path | None) -> Any:
    """The World or RobotProfile a mission names (or the default); None after an error."""
    from fctl.paths import resolve_reference

    stmt: ast.WorldRef | ast.RobotRef | None
    if kind == "world":
        stmt, ref = first(mission, ast.WorldRef), DEFAULT_WORLD
    else:
        stmt, ref = first(mission, ast.RobotRef), DEFAULT_ROBOT
    ref = stmt.ref if stmt is not None else ref
    where: ast.Node = stmt if stmt is not None else mission
    try:
        if kind == "world":
            from fctl.scenario.world import load_world

            return load_world(resolve_reference(ref, "worlds", base_dir))
        from fctl.scenario.robot import load_profile

        return load_profile(resolve_reference(ref, "robots", base_dir))
    except ConfigError as err:
        detail = (
            f"{err.path}: {err.key}: {err.message}" if err.key else f"{err.path}: {err.message}"
        )
        r.error("unknown-name", f"cannot load {kind} {ref!r}: {detail}", where, hint=err.hint)
    except FctlError as err:
        r.error("unknown-name", f"cannot load {kind} {ref!r}: {err.message}", where, hint=err.hint)
    return None


def _load_profiles(mission: ast.Mission, r: Reporter, base_dir: Path | None) -> dict[str, Any]:
    """The profiles of ``robots N: profile REF`` statements, by REF; errors at the statement."""
    from fctl.paths import resolve_reference
    from fctl.scenario.robot import load_profile

    out: dict[str, Any] = {}
    for stmt in all_of(mission, ast.RobotsStmt):
        if stmt.kind != "profile" or stmt.ref in out:
            continue
        try:
            # Any profile: a robot of another body (URDF, wheels, footprint, sensor mounts) is
            # built, driven, sensed and drawn as its own (a mixed team).
            out[stmt.ref] = load_profile(resolve_reference(stmt.ref, "robots", base_dir))
        except ConfigError as err:
            detail = (
                f"{err.path}: {err.key}: {err.message}" if err.key else f"{err.path}: {err.message}"
            )
            r.error(
                "unknown-name", f"cannot load robot {stmt.ref!r}: {detail}", stmt, hint=err.hint
            )
        except FctlError as err:
            r.error(
                "unknown-name",
                f"cannot load robot {stmt.ref!r}: {err.message}",
                stmt,
                hint=err.hint,
            )
    return out


def _check_sweep_values(mission: ast.Mission, world: Any, robot: Any) -> list[Diagnostic]:
    """Every value of every sweep checked as if given with --set, located at the value."""
    sweep = sweep_of(mission, 0)
    if sweep is None:
        return []
    r = Reporter(mission)
    if sweep.size > MAX_SWEEP_RUNS:
        stmt = first(mission, ast.SweepStmt)
        r.error(
            "sweep",
            f"the sweep makes {sweep.size} runs, more than {MAX_SWEEP_RUNS}",
            stmt or mission,
        )
        return r.found
    found: list[Diagnostic] = []
    for stmt in all_of(mission, ast.SweepStmt):
        for item in stmt.items:
            if not isinstance(item, ast.SweepParam):
                continue
            texts = expand_values(item.values)
            # A list value is blamed on itself; a range's values on the range.
            nodes = (
                list(item.values.values)
                if isinstance(item.values, ast.SweepList)
                else [item.values] * len(texts)
            )
            for text, node in zip(texts, nodes, strict=True):
                label = f"sweep {item.name}={text}"
                value = dataclasses.replace(parse_value(text, label), span=node.span, origin=label)
                try:
                    varied = apply_value(mission, item.name, value, relocate=False)
                except ParameterError as err:
                    r.error("sweep", f"{label}: {err.message}", node, hint=err.hint)
                    continue
                found += [
                    d
                    for d in check_mission(varied, world=world, robot=robot)
                    if d.severity == "error"
                ]
    return r.found + [d for i, d in enumerate(found) if d not in found[:i]]


# ---- the scenario ---------------------------------------------------------------------------


def _section(mission: ast.Mission, name: str) -> dict[str, Any]:
    table = SECTION_SPECS[name]
    return {p.name: convert(p.value, table[p.name]) for p in section_params(mission, name)}


def _with_fields(obj: Any, values: Mapping[str, Any], table: Mapping[str, Any]) -> Any:
    """``obj`` with each value put at its spec's field (``faults.dropout`` goes one level in)."""
    top: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for key, value in values.items():
        target = table[key].field or key
        head, _, leaf = target.partition(".")
        if leaf:
            nested.setdefault(head, {})[leaf] = value
        else:
            top[head] = value
    for head, inner in nested.items():
        top[head] = dataclasses.replace(getattr(obj, head), **inner)
    return dataclasses.replace(obj, **top)


def _scenario(
    mission: ast.Mission,
    world: Any,
    robot: Any,
    name: str,
    source: Path | None,
    loaded: Mapping[str, Any] | None = None,
) -> spec.Scenario:
    limits = _section(mission, "limits")
    team_robot = robot
    robot = _limited(robot, limits)
    placed = team_poses(mission, world)
    poses = tuple(p for p, _ in placed)
    n = len(poses)
    targets = formation_targets(mission, n)
    platoons = platoon_tree(mission, n)
    setpoints: list[tuple[int, str, float]] = platoons[1] if platoons is not None else []
    # Per-link and per-robot settings (checked: the scratch reporter stays empty).
    own = per_robot(mission, n, Reporter(mission))
    setpoints = setpoints + own.laws
    obstacle = _with_fields(
        spec.ObstacleSensor(), _section(mission, "obstacle"), SECTION_SPECS["obstacle"]
    )
    neighbour = _with_fields(
        spec.NeighbourSensor(), _section(mission, "neighbour"), SECTION_SPECS["neighbour"]
    )
    per: dict[str, Any] = {}
    for key, section, team_spec in (
        ("neighbours", "neighbour", neighbour),
        ("obstacles", "obstacle", obstacle),
    ):
        if own.sections.get(section):
            table = SECTION_SPECS[section]
            per[key] = tuple(
                _with_fields(team_spec, own.section(section, i), table) for i in range(n)
            )
    sensors = _sensors(mission, n, own.sensors)
    if sensors:
        per["sensors"] = sensors
    if own.profiles or own.sections.get("limits"):
        # The mission's limits hold for every robot, then each robot's own limits.
        profiles = []
        for i in range(n):
            ref = own.profiles.get(i)
            base = (loaded or {}).get(ref[0], team_robot) if ref is not None else team_robot
            profiles.append(_limited(_limited(base, limits), own.section("limits", i)))
        per["profiles"] = tuple(profiles)
    timing = _with_fields(spec.Timing(), _section(mission, "rates"), SECTION_SPECS["rates"])
    kwargs: dict[str, Any] = {}
    for key in ("duration", "seed", "dynamics", "collisions", "simulator", "trajectory"):
        given = setting(mission, key) or next((setting(mission, a) for a, k in SETTING_ALIASES.items() if k == key), None)
        if given is not None:
            kwargs[key] = convert(given.value, SETTING_SPECS[key])
    return spec.Scenario(
        world=world,
        robot=robot,
        team=spec.Team(poses=poses, targets=tuple(targets), setpoints=tuple(setpoints)),
        reference=_reference(mission),
        automaton=_automaton(mission, obstacle.range),
        neighbour=neighbour,
        obstacle=obstacle,
        timing=timing,
        leader_avoids=any(isinstance(s, ast.LeaderAvoids) for s in mission.statements),
        links=mission_links(mission, poses),
        leaderless=any(isinstance(s, ast.LeaderNone) for s in mission.statements),
        name=name,
        source=source,
        **per,
        **kwargs,
    )


def _sensors(mission: ast.Mission, n: int, own: Mapping[str, Mapping[int, Mapping[str, Any]]]) -> tuple[SensorSpec, ...]:
    """The registered sensors' instances in file order, their settings SI; each robot's own
    settings only where some robot has them (``robot 1: gps noise=0.1``)."""
    out = []
    for name, stmt in sensor_instances(mission).items():
        table = sensor_specs(stmt.kind.text)
        settings = {p.name: _setting(convert(p.value, table[p.name])) for p in stmt.params}
        mine = own.get(name, {})
        per = tuple(dict(mine.get(i, {})) for i in range(n)) if mine else ()
        out.append(SensorSpec(name, stmt.kind.text, settings, per))
    return tuple(out)


def _setting(value: Converted) -> Setting:
    # The checks let a sensor setting be a number, a switch, a word or a time window only
    # (no ramp, no f(t)).
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, tuple) and len(value) == 2:
        return (float(value[0]), float(value[1]))
    raise TypeError(f"not a sensor setting: {value!r}")


def _sensor_parameters(specs: tuple[SensorSpec, ...]) -> dict[str, Any]:
    """Each instance's kind and team settings (defaults filled in), for summary.json."""
    return {
        s.name: {"kind": s.kind, **{k: s.settings.get(k, d.default) for k, d in get_sensor(s.kind).all_settings().items()}}
        for s in specs
    }


def _limited(robot: Any, limits: Mapping[str, Any]) -> Any:
    # The actuator limits of the mission replace the profile's (checked to exist).
    return dataclasses.replace(robot, **limits) if limits else robot


def _reference(mission: ast.Mission) -> spec.LeaderReference:
    wp = next((s for s in mission.statements if isinstance(s, ast.LeaderWaypoints)), None)
    if wp is not None:
        values = {p.name: convert(p.value, WAYPOINT_SPECS[p.name]) for p in wp.params}
        points = tuple(point(p, with_heading=False) for p in wp.points)
        return spec.WaypointReference(points=points, **values)  # type: ignore[arg-type]
    functions = leader_functions(mission)
    if functions is not None:
        return spec.TimeReference(v=functions[0], omega=functions[1])
    segments = [(t, v, omega) for t, v, omega, _ in leader_schedule(mission)]
    if len(segments) == 1:
        return spec.ConstantReference(v=segments[0][1], omega=segments[0][2])
    return spec.ScheduleReference(segments=tuple(segments))


def compile_automaton(
    mission: ast.Mission, obstacle_range: float | None = None
) -> model.HybridAutomaton:
    """The automaton of a checked mission (no world or robot needed)."""
    if obstacle_range is None:
        values = _section(mission, "obstacle")
        obstacle_range = float(values.get("range", spec.ObstacleSensor().range))
    return _automaton(mission, obstacle_range)


def _automaton(mission: ast.Mission, obstacle_range: float) -> model.HybridAutomaton:
    events = CompileContext(obstacle_range, sensor_field_dims(mission))
    modes = tuple(_mode(m.name, m.body, m.dwell, m.final) for m in modes_of(mission))
    edges = tuple(
        model.Edge(
            source=e.source,
            target=e.target,
            guard=_guard(e.guard, events),
            priority=integer(e.priority) if e.priority is not None else 0,
            label=_edge_label(e.node, e.guard),
        )
        for e in edges_of(mission)
    )
    switching = _section(mission, "switching")
    hop = setting(mission, "hop_delay")
    kwargs = {SECTION_SPECS["switching"][k].field or k: v for k, v in switching.items()}
    if hop is not None:
        kwargs["hop_delay"] = convert(hop.value, SETTING_SPECS["hop_delay"])
    return model.HybridAutomaton(modes=modes, edges=edges, initial=modes[0].name, **kwargs)


def _edge_label(node: ast.Node, guard: ast.Guard) -> str:
    if isinstance(node, ast.For):
        return f"for {format_value(node.duration)}"
    return format_guard(guard)


def _mode(name: str, body: ast.Body, dwell: ast.Quantity | None, final: bool) -> model.Mode:
    terms = []
    for term in terms_of(body):
        table = law_specs(term.behaviour)
        values: dict[str, model.Value] = dict(get_law(term.behaviour).defaults)
        for p in term.params:
            values[p.name] = convert(p.value, table[p.name])  # type: ignore[assignment]
        terms.append(model.Term(term.behaviour, tuple(values.items())))
    weights: dict[str, Any] = dict(model.BLEND_PARAMS)
    if isinstance(body, ast.Blend):
        for p in body.params:
            weights[p.name] = convert(p.value, BLEND_SPECS[p.name])
    return model.Mode(
        name=name,
        terms=tuple(terms),
        alpha_s=weights["alpha_s"],
        beta_a=weights["beta_a"],
        min_dwell=number(dwell, "time") if dwell is not None else 0.0,
        final=final,
    )


def _guard(guard: ast.Guard, ctx: CompileContext) -> model.Guard:
    if isinstance(guard, ast.AllOf):
        return model.And(tuple(_guard(g, ctx) for g in guard.parts))
    if isinstance(guard, ast.AnyOf):
        return model.Or(tuple(_guard(g, ctx) for g in guard.parts))
    if isinstance(guard, ast.NotG):
        return model.Not(_guard(guard.part, ctx))
    # Each registered event says its numbers' units and defaults (obstacle: the range).
    value, duration, hysteresis = event_numbers(guard, ctx)
    return model.Event(
        guard.kind, value=value, duration=duration, scope=guard.scope, hysteresis=hysteresis,
        field=guard.field.text if guard.field is not None else "",
    )  # fmt: skip


# ---- expectations and the summary -----------------------------------------------------------


def _expectations(mission: ast.Mission) -> tuple[Expectation, ...]:
    out: list[Expectation] = []
    r = Reporter(mission)  # resolving a mode name of a checked mission reports nothing
    for stmt in mission.statements:
        if not isinstance(stmt, ast.EXPECTATIONS):
            continue
        where = str(stmt.span)
        name = format_statement(stmt).removeprefix("expect ")
        if isinstance(stmt, ast.ExpectNoCollision):
            out.append(Bound(name, "collisions", "==", 0.0, where=where))
        elif isinstance(stmt, ast.ExpectComplete):
            out.append(Complete(name, where=where))
        elif isinstance(stmt, ast.ExpectCompare):
            dim, _ = METRICS[stmt.metric]
            robot = integer(stmt.robot) if stmt.robot is not None else None
            after = number(stmt.after, "time") if stmt.after is not None else 0.0
            value, fn = _bound_value(stmt.value, dim)
            tolerance, relative = _tolerance(stmt.tolerance, dim)
            until = number(stmt.until, "time") if stmt.until is not None else None
            out.append(
                Bound(
                    name,
                    stmt.metric,
                    stmt.op,
                    value,
                    robot=robot,
                    after=after,
                    where=where,
                    fn=fn,
                    tolerance=tolerance,
                    relative=relative,
                    until=until,
                    index=integer(stmt.index) if stmt.index is not None else None,
                )
            )
        elif isinstance(stmt, ast.ExpectDecay):
            rate, _ = _bound_value(stmt.rate, "rate")
            tolerance, relative = _tolerance(stmt.tolerance, "rate")
            robot = integer(stmt.robot) if stmt.robot is not None else None
            out.append(
                Decay(
                    name,
                    rate,
                    number(stmt.start, "time"),
                    number(stmt.end, "time"),
                    tolerance,
                    relative=relative,
                    robot=robot,
                    where=where,
                    metric=stmt.metric,
                    index=integer(stmt.index) if stmt.index is not None else None,
                )
            )
        else:
            modes = resolve_mode_name(mission, stmt.mode, r, stmt)
            robot = integer(stmt.robot) if stmt.robot is not None else None
            out.append(ModeAt(name, modes, number(stmt.at, "time"), robot=robot, where=where))
    return tuple(out)


def _bound_value(
    value: ast.Quantity | ast.Expression, dim: str
) -> tuple[float, timefn.Expr | None]:
    """(the constant, None) or (its value at t = 0, the function of t) of a bound or rate."""
    if isinstance(value, ast.Quantity):
        return number(value, dim), None
    if timefn.uses_time(value.fn):
        return float(timefn.evaluate(value.fn, 0.0)), value.fn
    return float(timefn.evaluate(value.fn, 0.0)), None


def _tolerance(tol: ast.Tolerance | None, dim: str) -> tuple[float, bool]:
    """(tolerance, relative): ``+- 5%`` is (0.05, True), ``+- 0.002`` (0.002, False)."""
    if tol is None:
        return 0.0, False
    if tol.percent:
        return number(tol.value, "none") / 100.0, True
    return number(tol.value, dim), False


def _parameters(mission: ast.Mission, scenario: spec.Scenario) -> dict[str, Any]:
    """The effective values of the run, JSON-ready, for summary.json."""
    ref = scenario.reference
    robot = scenario.robot
    world_stmt = next((s for s in mission.statements if isinstance(s, ast.WorldRef)), None)
    robot_stmt = next((s for s in mission.statements if isinstance(s, ast.RobotRef)), None)
    return {
        "world": world_stmt.ref if world_stmt is not None else DEFAULT_WORLD,
        "robot": robot_stmt.ref if robot_stmt is not None else DEFAULT_ROBOT,
        "duration": scenario.duration,
        "seed": scenario.seed,
        "dynamics": scenario.dynamics,
        # Only where the mission names a simulator other than PyBullet: older summaries stay.
        **({"simulator": scenario.simulator} if scenario.simulator != PYBULLET else {}),
        "team": {
            "size": scenario.team.size,
            "poses": [list(p) for p in scenario.team.poses],
            "targets": list(scenario.team.targets),
        },
        "leader": {"kind": type(ref).__name__, **_plain(dataclasses.asdict(ref))},
        "leader_avoids": scenario.leader_avoids,
        # The interaction graph and a leaderless team only where the mission has them: older
        # summaries stay as they were.
        **({"links": links_record(scenario.links)} if scenario.links is not None else {}),
        **({"leaderless": True} if scenario.leaderless else {}),
        "neighbour": _plain({**dataclasses.asdict(scenario.neighbour), "rate": scenario.neighbour_rate}),
        "obstacle": _plain({**dataclasses.asdict(scenario.obstacle), "rate": scenario.obstacle_rate}),
        # Registered sensors only where the mission fits some: older summaries stay as they were.
        **({"sensors": _sensor_parameters(scenario.sensors)} if scenario.sensors else {}),
        "rates": _plain(dataclasses.asdict(scenario.timing)),
        "limits": {k: getattr(robot, k) for k in SECTION_SPECS["limits"] if hasattr(robot, k)},
        "automaton": {
            "initial": scenario.automaton.initial,
            "hop_delay": scenario.automaton.hop_delay,
            "default_dwell": scenario.automaton.default_dwell,
            "modes": {m.name: _mode_parameters(m) for m in scenario.automaton.modes},
        },
    }


def links_record(links: Links) -> dict[str, Any]:
    """The graph as summary.json lists it: pairs 1-based, each link's resolved values (null
    where unknown), the shape or null."""
    resolved = links.resolved()
    out: dict[str, Any] = {"pairs": [[k.a + 1, k.b + 1] for k in resolved]}
    for name in LINK_VALUES:
        out[name] = [_finite_or_none(getattr(k, name)) for k in resolved]
    out["shape"] = [list(c) for c in links.shape] if links.shape is not None else None
    return out


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _mode_parameters(mode: model.Mode) -> dict[str, Any]:
    out: dict[str, Any] = {t.behaviour: _recorded_params(t) for t in mode.terms}
    if len(mode.terms) > 1:
        out["alpha_s"] = _plain(mode.alpha_s)
        out["beta_a"] = _plain(mode.beta_a)
    if mode.min_dwell:
        out["dwell"] = mode.min_dwell
    return out


def _recorded_params(term: model.Term) -> dict[str, Any]:
    """A term's parameters as summary.json lists them: all but those the law leaves out at
    their default (``Param.recorded_at_default``)."""
    declared = get_law(term.behaviour).params
    return {
        k: _plain(v)
        for k, v in term.params
        if k not in declared or declared[k].recorded_at_default or v != declared[k].default
    }


def _plain(value: Any) -> Any:
    if isinstance(value, model.Ramp):
        return {"from": value.start, "to": value.end, "over": value.duration}
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
