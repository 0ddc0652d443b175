"""Per-robot and per-link settings: what ``robots 2, 4: ...`` and ``follows 2 -> 1 beta0=..`` mean.

One function, ``per_robot(mission, n, r)``, both checks these statements (reporting located
diagnostics into ``r``) and resolves them into what the compiler builds:

- ``laws``: (robot index, ``law.param``, SI value) triples, the shape of ``Team.setpoints``: the
  value replaces the mode's for that robot in every mode (ramps and defaults included). A
  link's ``d0``/``beta0`` is written for every set-point law (``setpoint=True``) the mission's
  modes use, so the follower keeps its own set-point whichever tracking law its mode runs
  (and the value must suit each: parallel takes only beta0 = +-90deg);
  ``robot 3: serial k=1`` is the serial law's only; ``robot 3: k=1`` every law of the
  mission's modes that has a ``k``.
- ``sections``: per robot, the neighbour and obstacle sensor settings and the actuator
  ``limits`` it has of its own (SI values by parameter name).
- ``profiles``: per robot, the robot profile it uses instead of the mission's ``robot``.
- ``sensors``: per sensor instance (``sensor gps = position``), each robot's own settings of it
  (``robot 1: gps noise=0.1``; SI values by setting name).

Some settings stay the team's (``TEAM_ONLY``): one sampling schedule, one ray fan (the laws see
one fan geometry), one delay line, one communication delay; a registered sensor's ``rate``
(one sampling schedule per instance).

Typical use::

    resolved = per_robot(mission, n, Reporter(mission))
    team = Team(poses, targets, setpoints=tuple(resolved.laws))
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

from fctl.dsl import ast
from fctl.dsl.diagnostics import Reporter, suggest
from fctl.dsl.schema import SECTION_SPECS, Spec, law_specs, sensor_specs
from fctl.dsl.structure import all_of, modes_of, sensor_instances, terms_of
from fctl.dsl.values import Converted, ValueProblem, convert, integer

# The sections a robot may have settings of its own in.
ROBOT_SECTIONS = ("neighbour", "obstacle", "limits")
# The parameters a link of the formation graph takes: the follower's set-point on it.
LINK_PARAMS = ("d0", "beta0")

# Settings that stay the team's, and why (the message of the error that refuses them).
TEAM_ONLY: Mapping[str, Mapping[str, str]] = {
    "neighbour": {
        "rate": "every robot samples on one schedule",
        "line_of_sight": "sight lines are cast for the whole team",
        "comm_delay": "the team shares one communication channel",
        "delay": "the team's samples share one delay line",
    },
    "obstacle": {
        "rays": "every robot's laws see one fan of rays",
        "fov": "every robot's laws see one fan of rays",
        "rate": "every robot samples on one schedule",
        "ignore_robots": "the fan's hits are sorted for the whole team",
        "enabled": "the fan is cast for the whole team",
        "delay": "the team's samples share one delay line",
    },
}
# A registered sensor's settings that stay the team's: the kernel samples an instance for the
# whole team on one schedule.
SENSOR_TEAM_ONLY: Mapping[str, str] = {"rate": "every robot samples it on one schedule"}


# claim(robot, what, node): False (and an error) when the robot was given ``what`` before.
Claim = Callable[[int, str, ast.Node], bool]


@dataclass
class PerRobot:
    """What the per-robot statements and link parameters of a mission set, resolved."""

    laws: list[tuple[int, str, float]] = field(default_factory=list)
    sections: dict[str, dict[int, dict[str, Converted]]] = field(default_factory=dict)
    profiles: dict[int, tuple[str, ast.RobotsStmt]] = field(default_factory=dict)
    sensors: dict[str, dict[int, dict[str, Converted]]] = field(default_factory=dict)

    def section(self, name: str, robot: int) -> dict[str, Converted]:
        return self.sections.get(name, {}).get(robot, {})


def setpoint_laws(mission: ast.Mission) -> list[str]:
    """The set-point laws (``setpoint=True``, with d0 and beta0) the mission's modes use."""
    from fctl.registry.laws import all_laws

    laws = all_laws()
    used = dict.fromkeys(t.behaviour for m in modes_of(mission) for t in terms_of(m.body))
    return [
        name
        for name in used
        if name in laws and laws[name].setpoint and set(LINK_PARAMS) <= set(laws[name].params)
    ]


def per_robot(mission: ast.Mission, n: int | None, r: Reporter) -> PerRobot:
    """Check and resolve the mission's per-robot and per-link settings (``n``: team size)."""
    out = PerRobot()
    # (robot, what) -> the node that first set it: a robot given one setting twice is an error.
    seen: dict[tuple[int, str], ast.Node] = {}

    def claim(robot: int, what: str, node: ast.Node) -> bool:
        first = seen.setdefault((robot, what), node)
        if first is node:
            return True
        r.error(
            "duplicate",
            f"robot {robot + 1} is given {what} twice",
            node,
            hint=f"first at line {first.span.line}",
        )
        return False

    _links(mission, n, r, out, claim)
    used = [t.behaviour for m in modes_of(mission) for t in terms_of(m.body)]
    instances = sensor_instances(mission)
    fitted = {s.name.text for s in all_of(mission, ast.SensorStmt)}
    for stmt in all_of(mission, ast.RobotsStmt):
        robots = robot_indices(stmt, n, r)
        if stmt.kind == "profile":
            for i in robots:
                if claim(i, "a robot profile", stmt):
                    out.profiles[i] = (stmt.ref, stmt)
        elif stmt.kind == "section":
            _section(stmt, robots, r, out, claim)
        elif stmt.kind == "law" and stmt.head in instances and stmt.head not in _law_names():
            _sensor(stmt, instances[stmt.head], robots, r, out, claim)
        elif stmt.kind == "law" and stmt.head in fitted:
            continue  # an instance of an unknown kind: reported at its statement
        else:
            _law_params(stmt, robots, r, out, claim, used, list(instances))
    return out


def robot_indices(stmt: ast.RobotsStmt, n: int | None, r: Reporter) -> list[int]:
    """The 0-based robots a statement names; errors for numbers outside the team."""
    out: list[int] = []
    for item in stmt.robots:
        try:
            low = integer(item.low, "robot")
            high = integer(item.high, "robot") if item.high is not None else low
        except ValueProblem as problem:
            r.error(
                problem.code, f"a robot number {problem.message}", problem.node, hint=problem.hint
            )
            continue
        if high < low:
            r.error(
                "team", f"the range {low}..{high} names no robot", item, hint=f"write {high}..{low}"
            )
            continue
        if n is not None and high > n:
            r.error("team", f"robot {high} does not exist: the team has {n} robots", item)
            continue
        for i in range(low - 1, high):
            if i in out:
                r.error("duplicate", f"robot {i + 1} is named twice", item)
            else:
                out.append(i)
    return out


def _plain(spec: Spec) -> Spec:
    # A robot's own value replaces the mode's in every mode: one number, not a ramp.
    return replace(spec, ramp=False)


def _value(r: Reporter, what: str, p: ast.Param, spec: Spec) -> Converted | None:
    if isinstance(p.value, ast.RampValue):
        r.error(
            "syntax",
            f"{what} of one robot is one number, not a ramp",
            p.value,
            hint="a robot's own value holds in every mode; ramps are written in a mode",
        )
        return None
    try:
        return convert(p.value, _plain(spec))
    except ValueProblem as problem:
        r.error(problem.code, f"{what} {problem.message}", problem.node, hint=problem.hint)
        return None


def _links(mission: ast.Mission, n: int | None, r: Reporter, out: PerRobot, claim: Claim) -> None:
    laws = setpoint_laws(mission)
    for stmt in all_of(mission, ast.FollowsStmt):
        for link in stmt.links:
            if not link.params:
                continue
            try:
                f = integer(link.follower, "robot")
            except ValueProblem:
                continue  # reported by the follows check
            if n is None or not 2 <= f <= n:
                continue  # reported by the follows check
            for p in link.params:
                if p.name not in LINK_PARAMS:
                    hint = suggest(p.name, LINK_PARAMS) or (
                        "a link takes its follower's set-point, d0 and beta0; other settings "
                        f"of robot {f} are written 'robot {f}: serial {p.name}=...'"
                    )
                    r.error("unknown-name", f"a link has no parameter {p.name!r}", p, hint=hint)
                    continue
                if not laws:
                    r.error(
                        "unknown-name",
                        f"no mode of this mission tracks a set-point: the link's {p.name} has no law to go to",
                        p,
                        hint="set-point laws: serial, parallel",
                    )
                    continue
                for b in laws:
                    value = _value(r, f"robot {f}'s {b} {p.name}", p, law_specs(b)[p.name])
                    if value is None:
                        break  # one message per value is enough
                    if claim(f - 1, f"{b}.{p.name}", p):
                        out.laws.append((f - 1, f"{b}.{p.name}", float(value)))  # type: ignore[arg-type]


def _section(
    stmt: ast.RobotsStmt, robots: list[int], r: Reporter, out: PerRobot, claim: Claim
) -> None:
    name = stmt.head
    if name not in ROBOT_SECTIONS:
        r.error(
            "team",
            f"'{name}' settings are the team's, not one robot's",
            stmt,
            hint="robots have their own " + ", ".join(ROBOT_SECTIONS) + " settings",
        )
        return
    own = out.sections.setdefault(name, {})
    _own_values(stmt, robots, r, claim, SECTION_SPECS[name], TEAM_ONLY.get(name, {}), name, f"the '{name}' statement", own)


def _sensor(
    stmt: ast.RobotsStmt,
    instance: ast.SensorStmt,
    robots: list[int],
    r: Reporter,
    out: PerRobot,
    claim: Claim,
) -> None:
    """``robot 1: gps noise=0.1``: the robots' own settings of the sensor instance ``gps``."""
    name = stmt.head
    if not stmt.params:
        r.error("syntax", f"'{name}' sets nothing here: write its settings", stmt, hint=f"e.g. {name} fitted=off")
        return
    own = out.sensors.setdefault(name, {})
    where = f"the 'sensor {name}' statement, line {instance.span.line}"
    _own_values(stmt, robots, r, claim, sensor_specs(instance.kind.text), SENSOR_TEAM_ONLY, f"sensor {name}", where, own)


def _own_values(
    stmt: ast.RobotsStmt,
    robots: list[int],
    r: Reporter,
    claim: Claim,
    table: Mapping[str, Spec],
    only: Mapping[str, str],
    label: str,
    team_statement: str,
    store: dict[int, dict[str, Converted]],
) -> None:
    """The robots' own values of a section's or a sensor's settings into ``store`` (by robot):
    each a known setting (``table``) that is not the team's (``only``: why not)."""
    for p in stmt.params:
        if p.name in only:
            r.error(
                "team",
                f"{label} {p.name} is the team's, not one robot's: {only[p.name]}",
                p,
                hint=f"write it in {team_statement}",
            )
            continue
        if p.name not in table:
            choices = [k for k in table if k not in only]
            hint = suggest(p.name, choices) or "parameters: " + ", ".join(choices)
            r.error("unknown-name", f"{label} has no parameter {p.name!r}", p, hint=hint)
            continue
        value = _value(r, f"{label} {p.name}", p, table[p.name])
        if value is None:
            continue
        for i in robots:
            if claim(i, f"{stmt.head} {p.name}", p):
                store.setdefault(i, {})[p.name] = value


def _law_names() -> list[str]:
    from fctl.registry.laws import law_names

    return law_names()


def _law_params(
    stmt: ast.RobotsStmt,
    robots: list[int],
    r: Reporter,
    out: PerRobot,
    claim: Claim,
    used: list[str],
    instances: list[str],
) -> None:
    from fctl.registry.laws import all_laws, law_names

    if stmt.kind == "law":
        law = stmt.head
        if law not in all_laws():
            hint = suggest(law, [*law_names(), *ROBOT_SECTIONS, "profile", *instances])
            r.error("unknown-name", f"unknown law, sensor or setting {law!r}", stmt, hint=hint)
            return
        if not stmt.params:
            r.error(
                "syntax",
                f"'{law}' sets nothing here: write its parameters",
                stmt,
                hint=f"e.g. {law} k=1",
            )
            return
        if law not in used and not all_laws()[law].builtin:
            r.error("unknown-name", f"no mode uses the law {law!r}", stmt)
            return
        candidates = [law]
    else:
        candidates = list(dict.fromkeys(used))
    for p in stmt.params:
        laws = [b for b in candidates if p.name in law_specs(b)]
        if not laws:
            names = sorted({k for b in candidates for k in law_specs(b)})
            owner = (
                f"the law {stmt.head!r}"
                if stmt.kind == "law"
                else "the laws of this mission's modes"
            )
            hint = suggest(p.name, names)
            if hint is None and p.name in {k for t in SECTION_SPECS.values() for k in t}:
                hint = f"sensor settings are written 'robot N: neighbour {p.name}=...'"
            r.error(
                "unknown-name",
                f"{owner} have no parameter {p.name!r}"
                if stmt.kind != "law"
                else f"{owner} has no parameter {p.name!r}",
                p,
                hint=hint or "parameters: " + ", ".join(names),
            )
            continue
        for b in laws:
            value = _value(r, f"{b} {p.name}", p, law_specs(b)[p.name])
            if value is None:
                break
            for i in robots:
                if claim(i, f"{b}.{p.name}", p):
                    out.laws.append((i, f"{b}.{p.name}", float(value)))  # type: ignore[arg-type]
