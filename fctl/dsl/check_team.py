"""Static checks of what the team is asked against what it can do: warnings, with a location.

- ``shared-setpoint``: followers of one target that hold one set-point in every mode converge
  onto one spot (a naive V, ``follows 2 -> 1, 3 -> 1`` with one serial set-point), unless the
  mission says it means it (``follows ... shared=on``);
- ``setpoint-sensor``: a set-point the neighbour sensor cannot see (d0 beyond its range, beta0
  outside its field of view): the follower loses its target where it is meant to be;
- ``leader-limits``: a leader reference above the robot's ``v_max`` or ``omega_max`` (a
  function of t sampled at every control tick): the leader cannot drive what is written;
- ``sensor-range``: a sensor range far beyond the world's extent, usually a unit slip
  (``range=300`` meant as cm).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

from fctl.dsl import ast
from fctl.dsl.diagnostics import Reporter
from fctl.dsl.per_robot import per_robot
from fctl.dsl.placement import formation_targets, platoon_tree
from fctl.dsl.schema import FOLLOWS_SPECS, SECTION_SPECS, WAYPOINT_SPECS
from fctl.dsl.structure import all_of, modes_of, section_params, terms_of
from fctl.dsl.values import ValueProblem, convert, number, real
from fctl.registry import all_laws
from fctl.registry.laws import Law

if TYPE_CHECKING:
    from fctl.dsl.check import Context

# (law, d0, beta0) of one tracking term, the values it settles at (a ramp's end).
Spot = tuple[str, float, float]

# A range this many times the world's diagonal cannot be meant: nothing in the world lies
# farther than one diagonal from a robot inside it, and robots leave it only by a few metres.
FAR_BEYOND = 10.0


def check_formation(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    """Siblings on one spot, and set-points outside the neighbour sensor. Needs a valid graph."""
    n = ctx.team_size
    if n is None or n < 2:
        return
    targets = formation_targets(mission, n)
    platoons = platoon_tree(mission, n)
    overrides = {(i, key): value for i, key, value in (platoons[1] if platoons else [])}
    # Per-link and per-robot set-points (checked already: a scratch reporter keeps them quiet).
    own = per_robot(mission, n, Reporter(mission)).laws
    overrides.update({(i, key): value for i, key, value in own})
    laws = all_laws()
    modes = modes_of(mission)
    spots = [_spots(i, modes, laws, overrides) for i in range(n)]
    _check_siblings(mission, r, targets, spots)
    _check_sensor_reach(mission, r, ctx, modes, laws, overrides)


def check_leader_limits(
    mission: ast.Mission, r: Reporter, ctx: Context, robot: Any, own: Mapping[str, Any] | None = None
) -> None:
    """Leader references above the robot's speed and turn-rate limits (``limits`` applied, then
    the leader's own ``robot 1: limits ...``, ``own``); ``robot`` is the leader's profile."""
    limits = {"v": float(getattr(robot, "v_max", math.inf)), "omega": float(getattr(robot, "omega_max", math.inf))}
    for p in section_params(mission, "limits"):
        key = {"v_max": "v", "omega_max": "omega"}.get(p.name)
        if key is not None and isinstance(p.value, ast.Quantity):
            try:
                limits[key] = real(convert(p.value, SECTION_SPECS["limits"][p.name]))
            except ValueProblem:
                return  # reported by the section's check
    for name, key in (("v_max", "v"), ("omega_max", "omega")):
        if own and name in own:
            limits[key] = float(own[name])
    unit = {"v": "m/s", "omega": "rad/s"}
    limit_name = {"v": "v_max", "omega": "omega_max"}
    for name, t, value, node in _leader_peaks(mission, ctx):
        if abs(value) > limits[name] * (1 + 1e-12):
            when = f" at t={t:g} s" if t is not None else ""
            r.warning(
                "leader-limits",
                f"the leader's {name} reaches {value:g} {unit[name]}{when}, above the robot's "
                f"{limit_name[name]}={limits[name]:g} {unit[name]}: it will drive slower than written",
                node,
                hint=f"lower the reference or raise 'limits {limit_name[name]}=...' (a unit slip? cm/s, deg/s)",
            )


def check_world_extent(mission: ast.Mission, r: Reporter, world: Any) -> None:
    """Sensor ranges far beyond a world with obstacles or bounds."""
    if world is None or (getattr(world, "bounds", None) is None and not world.obstacle_count):
        return  # an empty, unbounded world: any range is as good as another
    box = world.extent()
    diagonal = math.hypot(box.xmax - box.xmin, box.ymax - box.ymin)
    for section in ("neighbour", "obstacle"):
        for p in section_params(mission, section):
            if p.name != "range" or not isinstance(p.value, ast.Quantity):
                continue
            try:
                value = number(p.value, "length", "positive")
            except ValueProblem:
                continue
            if value > FAR_BEYOND * diagonal:
                r.warning(
                    "sensor-range",
                    f"{section} range={value:g} m is far beyond the world "
                    f"({box.xmax - box.xmin:g} m x {box.ymax - box.ymin:g} m)",
                    p,
                    hint="a unit slip? a bare number is in metres ('150cm')",
                )


# ---- set-points -----------------------------------------------------------------------------


def _spots(
    robot: int,
    modes: Iterable[Any],
    laws: dict[str, Law] | Any,
    overrides: dict[tuple[int, str], float],
) -> set[Spot]:
    """The set-points a robot settles at, over every mode it may be in."""
    out: set[Spot] = set()
    for mode in modes:
        for term in terms_of(mode.body):
            law = laws.get(term.behaviour)
            if law is None or not law.setpoint or "d0" not in law.params:
                continue
            values = []
            for name in ("d0", "beta0"):
                key = (robot, f"{term.behaviour}.{name}")
                final = overrides.get(key, _final(term, law, name))
                values.append(final)
            if None not in values:
                out.add((term.behaviour, values[0], values[1]))  # type: ignore[arg-type]
    return out


def _final(term: ast.Term, law: Law, name: str) -> float | None:
    """The SI value a term's parameter settles at: a ramp's end, the written value, the default."""
    for p in term.params:
        if p.name == name:
            value = p.value.end if isinstance(p.value, ast.RampValue) else p.value
            if not isinstance(value, ast.Quantity):
                return None
            try:
                return number(value, law.params[name].dim)
            except ValueProblem:
                return None
    return law.defaults.get(name, 0.0 if name == "beta0" else None)


def _check_siblings(
    mission: ast.Mission, r: Reporter, targets: list[int], spots: list[set[Spot]]
) -> None:
    if _shared_is_meant(mission):
        return
    links = {
        int(link.follower.magnitude) - 1: link
        for stmt in all_of(mission, ast.FollowsStmt)
        for link in stmt.links
    }
    first: dict[tuple[int, Spot], int] = {}
    for i, target in enumerate(targets):
        # Only a robot with one set-point in every mode is sure to sit on it: with several, the
        # automaton may put siblings in different modes (missions/examples/v_formation_tree).
        if target < 0 or len(spots[i]) != 1:
            continue
        spot = next(iter(spots[i]))
        other = first.setdefault((target, spot), i)
        if other == i:
            continue
        law, d0, beta0 = spot
        team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
        node: ast.Node = links.get(i) or team or mission
        r.warning(
            "shared-setpoint",
            f"robots {other + 1} and {i + 1} both follow robot {target + 1} at one set-point "
            f"({law} d0={d0:g} m beta0={math.degrees(beta0):g}deg): they converge onto one spot",
            node,
            hint=f"give siblings their own set-points on their links ('follows {other + 1} -> {target + 1} "
            f"beta0=-35deg, {i + 1} -> {target + 1} beta0=35deg'), or write 'follows ... shared=on' "
            "if they are meant to meet",
        )


def _shared_is_meant(mission: ast.Mission) -> bool:
    for stmt in all_of(mission, ast.FollowsStmt):
        for p in stmt.params:
            if p.name == "shared":
                try:
                    return bool(convert(p.value, FOLLOWS_SPECS["shared"]))
                except ValueProblem:
                    return False
    return False


def _check_sensor_reach(
    mission: ast.Mission,
    r: Reporter,
    ctx: Context,
    modes: Iterable[Any],
    laws: dict[str, Law] | Any,
    overrides: dict[tuple[int, str], float],
) -> None:
    """A set-point the follower's neighbour sensor cannot see at: it loses its target there."""
    half_fov = ctx.neighbour_fov / 2.0
    for mode in modes:
        for term in terms_of(mode.body):
            law = laws.get(term.behaviour)
            if law is None or not law.setpoint or "d0" not in law.params:
                continue
            d0 = _final(term, law, "d0")
            beta0 = _final(term, law, "beta0")
            node = next((p for p in term.params if p.name == "d0"), term)
            if d0 is not None and d0 > ctx.neighbour_range:
                r.warning(
                    "setpoint-sensor",
                    f"{term.behaviour} d0={d0:g} m is beyond the neighbour sensor's range "
                    f"({ctx.neighbour_range:g} m): the follower loses its target at its set-point",
                    node,
                    hint="a unit slip? a bare number is in metres ('80cm'); or raise 'neighbour range=...'",
                )
            node = next((p for p in term.params if p.name == "beta0"), term)
            if beta0 is not None and abs(beta0) > half_fov + 1e-12:
                r.warning(
                    "setpoint-sensor",
                    f"{term.behaviour} beta0={math.degrees(beta0):g}deg lies outside the neighbour "
                    f"sensor's field of view ({math.degrees(ctx.neighbour_fov):g}deg): the follower "
                    "cannot see its target at its set-point",
                    node,
                    hint="widen 'neighbour fov=...'",
                )
    own = _own_setpoint_nodes(mission)
    for (i, key), value in overrides.items():
        spot = own.get((i, key.rpartition(".")[2]))
        if spot is not None and key.endswith(".d0") and value > ctx.neighbour_range:
            r.warning(
                "setpoint-sensor",
                f"robot {i + 1}'s d0={value:g} m is beyond the neighbour sensor's range "
                f"({ctx.neighbour_range:g} m): it loses its target at its set-point",
                spot,
                hint="a unit slip? a bare number is in metres ('80cm'); or raise 'neighbour range=...'",
            )
            own.pop((i, "d0"))  # once per robot, not once per law
    heads = {
        key: value
        for key, value in overrides.items()
        if key[1].endswith(".d0") and (key[0], "d0") not in _own_setpoint_nodes(mission)
    }
    if heads and max(heads.values()) > ctx.neighbour_range:
        team = next(s for s in mission.statements if isinstance(s, ast.TeamStmt))
        r.warning(
            "setpoint-sensor",
            f"platoon heads keep {max(heads.values()):g} m from the head before them, beyond the "
            f"neighbour sensor's range ({ctx.neighbour_range:g} m)",
            team,
            hint="reduce the spacing or raise 'neighbour range=...'",
        )


def _own_setpoint_nodes(mission: ast.Mission) -> dict[tuple[int, str], ast.Param]:
    """(robot index, d0 or beta0) -> the link or per-robot parameter that set it."""
    out: dict[tuple[int, str], ast.Param] = {}
    for stmt in all_of(mission, ast.FollowsStmt):
        for link in stmt.links:
            for p in link.params:
                out.setdefault((int(link.follower.magnitude) - 1, p.name), p)
    for robots in all_of(mission, ast.RobotsStmt):
        if robots.kind in ("law", "params"):
            for item in robots.robots:
                high = item.high if item.high is not None else item.low
                for i in range(int(item.low.magnitude) - 1, int(high.magnitude)):
                    for p in robots.params:
                        if p.name in ("d0", "beta0"):
                            out.setdefault((i, p.name), p)
    return out


# ---- the leader -----------------------------------------------------------------------------


def _leader_peaks(
    mission: ast.Mission, ctx: Context
) -> list[tuple[str, float | None, float, ast.Node]]:
    """(setting, time or None, value, node): the largest |v| and |omega| the leader is given."""
    if ctx.leader_peaks:
        return list(ctx.leader_peaks)
    peaks: list[tuple[str, float | None, float, ast.Node]] = []
    for wp in all_of(mission, ast.LeaderWaypoints):
        for p in wp.params:
            if p.name == "speed" and isinstance(p.value, ast.Quantity):
                try:
                    peaks.append(("v", None, real(convert(p.value, WAYPOINT_SPECS["speed"])), p))
                except ValueProblem:
                    pass
    for seg in ctx.segments:
        for name, value in (("v", seg.v), ("omega", seg.omega)):
            params = getattr(seg.node, "params", ())
            node = next((p for p in params if p.name == name), None)
            if node is None:
                continue  # carried over from an earlier segment (or the default): reported there
            peaks.append((name, None, value, node))
    return peaks
