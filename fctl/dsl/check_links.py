"""Checks of a mission's interaction graph (``links``, ``shape``, ``leader none``) and of the
laws that act over it (``register_law(links=..., reads=...)``).

What is written (``check_link_statements``): robots that exist, no robot linked with itself,
no pair linked twice, a link's parameters (dx and dy together, or d and bearing: not both
kinds), a ring of at least 3 robots, one shape point per robot, ``leader none`` alone among
the leader statements.

What the laws need (``check_link_laws``): a law declared with ``links`` has a ``links``
statement; a law declared with ``reads=(kind, settings)`` finds exactly one sensor of that
kind, whose settings (and each robot's own) are the required ones.

What the graph is (``check_graph``, once the rest checks clean, on the compiled links): every
value a link law reads is known (its own or the shape's), the graph is connected, a distance
law's target formation is infinitesimally rigid and a bearing law's infinitesimally bearing
rigid (``fctl.graph.rigidity``): at the shape's positions when the links take their values
from the shape alone, otherwise generically (at ``generic_positions``, a fixed draw), which
the message says.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from fctl.dsl import ast
from fctl.dsl.check import Context, check_params, value_or_none
from fctl.dsl.diagnostics import Reporter
from fctl.dsl.format import format_number
from fctl.dsl.links import WrittenLink, mission_links, written_links
from fctl.dsl.schema import LINK_SPECS, sensor_specs
from fctl.dsl.structure import all_of, first, modes_of, sensor_instances, terms_of
from fctl.dsl.values import ValueProblem, convert, integer, number, point
from fctl.graph.rigidity import (
    GENERIC_SEED,
    bearing_rigidity_rank,
    bracing,
    components,
    generic_positions,
    needed_rank,
    rigidity_rank,
)
from fctl.registry.laws import Law, all_laws
from fctl.registry.sensors import get_sensor
from fctl.scenario.links import MAX_LINKED_ROBOTS, MAX_LINKS, ResolvedLink

_LEADER_STATEMENTS = (ast.LeaderSet, ast.LeaderAt, ast.LeaderWaypoints, ast.LeaderAvoids)
_LINK_HINT = "write e.g. 'links ring' or 'links 1-2, 2-3, 3-1', and 'shape at ...' for the desired positions"


# ---- what is written --------------------------------------------------------------------------


# The rank checks build dense matrices (a row per link, 2N columns): up to 200 robots, the
# complete graph's is 19,900 x 400. Suggesting a bracing link costs a rank per candidate pair.
MAX_RIGIDITY_ROBOTS = 200
MAX_BRACING_ROBOTS = 40

def check_link_statements(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    """Report every problem of the ``links``, ``shape`` and ``leader none`` statements."""
    n = ctx.team_size
    stmt = first(mission, ast.LinksStmt)
    if stmt is not None and n is not None and n > MAX_LINKED_ROBOTS:
        r.error("links", f"a team with links has at most {MAX_LINKED_ROBOTS} robots (the laws' tables are N x N); this one has {n}", stmt)
        return
    if stmt is not None and stmt.graph is not None and stmt.graph.text == "complete" and n is not None and n * (n - 1) // 2 > MAX_LINKS:
        r.error("links", f"links complete on {n} robots is {n * (n - 1) // 2} links, more than {MAX_LINKS}", stmt.graph, hint="a proximity graph that follows the robots: links complete on fewer robots, or a sensor range")
        return
    if stmt is not None:
        if stmt.graph is None:
            _check_listed(stmt, r, n)
        else:
            _check_named(stmt, r, n)
    shape = first(mission, ast.ShapeStmt)
    if shape is not None:
        for p in shape.points:
            value_or_none(r, point, "a shape point", p, False)
        if n is not None and len(shape.points) != n:
            r.error("links", f"shape has {len(shape.points)} points for {n} robots", shape, hint="give one point per robot")
        if stmt is None:
            r.error("links", "shape gives the desired positions of the linked robots, and the mission has no 'links'", shape, hint=_LINK_HINT)
    none = first(mission, ast.LeaderNone)
    if none is not None:
        for other in (s for s in mission.statements if isinstance(s, _LEADER_STATEMENTS)):
            r.error(
                "leader",
                "a leaderless team ('leader none') has no leader settings, schedule, waypoints or avoidance",
                other,
                hint=f"'leader none' is at line {none.span.line}; keep one or the other",
            )


def _check_listed(stmt: ast.LinksStmt, r: Reporter, n: int | None) -> None:
    seen: dict[frozenset[int], ast.GraphLink] = {}
    for k in stmt.links:
        a = value_or_none(r, integer, "a robot number", k.a, "robot")
        b = value_or_none(r, integer, "a robot number", k.b, "robot")
        _check_params(r, k.params, f"link {_text(k.a)}-{_text(k.b)}")
        if a is None or b is None:
            continue
        if n is not None and max(a, b) > n:
            r.error("team", f"robot {max(a, b)} does not exist: the team has {n} robots", k)
        elif a == b:
            r.error("team", f"robot {a} cannot be linked with itself", k)
        elif frozenset((a, b)) in seen:
            earlier = seen[frozenset((a, b))]
            r.error("duplicate", f"robots {a} and {b} are linked twice", k, hint=f"first at line {earlier.span.line}, column {earlier.span.column}")
        else:
            seen[frozenset((a, b))] = k


def _check_named(stmt: ast.LinksStmt, r: Reporter, n: int | None) -> None:
    assert stmt.graph is not None
    kind = stmt.graph.text
    if kind == "ring" and n is not None and n < 3:
        r.error("links", f"a ring links at least 3 robots; the team has {n}", stmt.graph, hint="link two robots with 'links 1-2'")
    if stmt.radius is not None:
        value_or_none(r, number, "links within", stmt.radius, "length", "positive")
    _check_params(r, stmt.params, f"links {kind}")


def _check_params(r: Reporter, params: tuple[ast.Param, ...], owner: str) -> None:
    """A link's parameters: known names and values, dx with dy, not both kinds of target."""
    values = check_params(r, params, LINK_SPECS, owner)
    by_name = {p.name: p for p in params}
    for one, other in (("dx", "dy"), ("dy", "dx")):
        if one in values and other not in by_name:
            r.error("links", f"{owner} gives {one} without {other}: a displacement is dx and dy together", by_name[one], hint=f"write {one}=... {other}=..., or d=... bearing=...")
    if "dx" in values and "dy" in values:
        for name in ("d", "bearing"):
            if name in values:
                r.error("links", f"{owner} gives both its displacement (dx, dy) and its {name}, which follows from it", by_name[name], hint="write dx=... dy=... or d=... bearing=...")


def _text(q: ast.Quantity) -> str:
    return format_number(q.magnitude) + q.unit


# ---- what the laws need -----------------------------------------------------------------------


def link_law_terms(mission: ast.Mission) -> list[tuple[Law, ast.Term]]:
    """Each registered law of the modes that declares ``links`` or ``reads``, with its first term."""
    laws = all_laws()
    out: dict[str, tuple[Law, ast.Term]] = {}
    for mode in modes_of(mission):
        for term in terms_of(mode.body):
            law = laws.get(term.behaviour)
            if law is not None and (law.links or law.reads is not None):
                out.setdefault(law.name, (law, term))
    return list(out.values())


def check_link_laws(mission: ast.Mission, r: Reporter) -> None:
    """A link law without ``links``; a law's ``reads`` without its one, rightly set sensor; a
    law that tracks a target in a leaderless team, where robot 1 has none."""
    has_links = first(mission, ast.LinksStmt) is not None
    none = first(mission, ast.LeaderNone)
    if none is not None:
        _check_leaderless_laws(mission, r, none)
    for law, term in link_law_terms(mission):
        if law.links and not has_links:
            r.error("links", f"the {law.name} law acts over the interaction graph, and the mission has no 'links'", term, hint=_LINK_HINT)
        if law.reads is not None:
            _check_reads(mission, r, law, term)


def _check_leaderless_laws(mission: ast.Mission, r: Reporter, none: ast.LeaderNone) -> None:
    laws = all_laws()
    told: set[str] = set()
    for mode in modes_of(mission):
        for term in terms_of(mode.body):
            law = laws.get(term.behaviour)
            if law is not None and "target" in law.needs and law.name not in told:
                told.add(law.name)
                r.error(
                    "leader",
                    f"the {law.name} law tracks a target, and in a leaderless team ('leader none', line {none.span.line}) robot 1 has none",
                    term,
                    hint="a leaderless team runs laws over its links (consensus, distance, bearing); or give the team a leader",
                )


def _check_reads(mission: ast.Mission, r: Reporter, law: Law, term: ast.Term) -> None:
    assert law.reads is not None
    kind, required = law.reads
    fitted = [s for s in sensor_instances(mission).values() if s.kind.text == kind]
    wanted = " ".join(f"{k}={_shown(v)}" for k, v in required.items())
    if not fitted:
        r.error("sensor", f"the {law.name} law reads a {kind} sensor, and the mission fits none", term, hint=f"fit one: 'sensor {kind} {wanted}'".replace("  ", " ").rstrip())
        return
    if len(fitted) > 1:
        names = ", ".join(s.name.text for s in fitted)
        r.error("sensor", f"the {law.name} law reads the one {kind} sensor, and the mission fits {len(fitted)}: {names}", term, hint=f"keep one {kind} sensor")
        return
    stmt = fitted[0]
    settings = get_sensor(kind).all_settings()
    table = sensor_specs(kind)
    for name, want in required.items():
        if name not in settings:
            r.error("sensor", f"the {law.name} law requires {kind} setting {name!r}, which a {kind} sensor does not have", term)
            continue
        written = next((p for p in stmt.params if p.name == name), None)
        value = _setting(written, table[name]) if written is not None else settings[name].default
        if written is None and value != want:
            r.error("sensor", f"sensor {stmt.name.text} has {name}={_shown(value)} (its default); the {law.name} law reads {kind} with {name}={_shown(want)}", stmt, hint=f"write {name}={_shown(want)} in 'sensor {stmt.name.text} ...'")
        elif written is not None and value is not None and value != want:
            r.error("sensor", f"sensor {stmt.name.text} {name}={_shown(value)}: the {law.name} law reads {kind} with {name}={_shown(want)}", written, hint=f"write {name}={_shown(want)}")
        for own in all_of(mission, ast.RobotsStmt):
            if own.kind != "law" or own.head != stmt.name.text:
                continue
            for p in own.params:
                mine = _setting(p, table[name]) if p.name == name else None
                if mine is not None and mine != want:
                    r.error("sensor", f"sensor {stmt.name.text} {name}={_shown(mine)} on some robots: the {law.name} law reads {kind} with {name}={_shown(want)} on every robot", p, hint=f"write {name}={_shown(want)} or leave it to the team's")


def _setting(p: ast.Param, spec: Any) -> Any:
    try:
        return convert(p.value, spec)
    except ValueProblem:
        return None  # reported by the sensor checks


def _shown(value: Any) -> str:
    return format_number(value) if isinstance(value, float) else str(value)


# ---- what the graph is ------------------------------------------------------------------------


def check_graph(mission: ast.Mission, r: Reporter, ctx: Context, world: Any) -> None:
    """Known values, connectivity and rigidity of the compiled graph, for the laws on it.

    Call on a mission that checked clean so far: every number converts."""
    from fctl.dsl.placement import team_poses

    stmt = first(mission, ast.LinksStmt)
    laws = [law for law, _ in link_law_terms(mission) if law.links]
    if stmt is None or not laws or ctx.team_size is None:
        return
    starts = [pose for pose, _ in team_poses(mission, world)]
    if len(starts) != ctx.team_size:
        return  # the world's starts are unknown here (no world): nothing to place ``within`` on
    n = len(starts)
    written = written_links(stmt, n, starts)
    if len(written) > MAX_LINKS:
        r.error("links", f"the graph has {len(written)} links, more than {MAX_LINKS}", stmt, hint="a smaller radius")
        return
    links = mission_links(mission, starts)
    assert links is not None
    resolved = links.resolved()
    if not _values_known(r, laws, written, resolved):
        return
    pairs = links.pairs()
    parts = components(n, pairs)
    if len(parts) > 1:
        shown = ", ".join("{" + ", ".join(str(i + 1) for i in part) + "}" for part in parts)
        names = " and ".join(law.name for law in laws)
        r.error("links", f"the interaction graph is disconnected: its components are {shown}; the {names} law needs a connected graph", stmt, hint="link the components")
        return
    # The target is the shape only where no link asks for values of its own.
    if links.shape is not None and not any(w.params for w in written):
        where, positions = "at the shape's positions", np.asarray(links.shape, dtype=float)
    else:
        why = "no shape" if links.shape is None else "links with values of their own"
        where, positions = f"checked generically ({why}): at generic positions, seed {GENERIC_SEED}", generic_positions(n)
    if n > MAX_RIGIDITY_ROBOTS:
        if any(v in law.links for law in laws for v in ("d", "bearing")):
            r.warning("links", f"rigidity not checked: {n} robots, more than {MAX_RIGIDITY_ROBOTS} (the rank of a dense matrix of 2N columns per link)", stmt)
        return
    for law in laws:
        if "d" in law.links:
            _check_rigid(r, stmt, law, pairs, positions, where, rigidity_rank, ("rigid", "rigidity matrix", "every linked distance"))
        if "bearing" in law.links:
            _check_rigid(r, stmt, law, pairs, positions, where, bearing_rigidity_rank, ("bearing rigid", "bearing rigidity matrix", "every linked bearing"))


def _values_known(r: Reporter, laws: list[Law], written: list[WrittenLink], resolved: Sequence[ResolvedLink]) -> bool:
    """Report each link whose value a law reads is unknown (NaN), or a distance of zero."""
    ok = True
    for w, k in zip(written, resolved, strict=True):
        for law in laws:
            missing = [v for v in law.links if not np.isfinite(getattr(k, v))]
            if missing:
                ok = False
                r.error("links", f"link {w.label} has no {missing[0]}: the {law.name} law reads each link's {', '.join(law.links)}", w.node, hint="give the desired positions ('shape at ...') or the link's own values")
            elif "d" in law.links and k.d == 0.0:
                ok = False
                r.error("links", f"link {w.label} asks for distance 0: the {law.name} law needs robots {w.a + 1} and {w.b + 1} apart", w.node, hint="give them different points in 'shape at ...'")
    return ok


def _check_rigid(
    r: Reporter,
    stmt: ast.LinksStmt,
    law: Law,
    pairs: list[tuple[int, int]],
    positions: Any,
    where: str,
    rank_of: Callable[..., int],
    words: tuple[str, str, str],
) -> None:
    """One error when the rank of the law's matrix at ``positions`` falls short of 2N - 3;
    ``words``: (the kind of rigidity, its matrix, what a deformation keeps)."""
    what, matrix, kept = words
    n = len(positions)
    rank, need = rank_of(positions, pairs), needed_rank(n)
    if rank >= need:
        return
    # The search adds one candidate link at a time: O(N^2) ranks, so only for small teams.
    extra = bracing(positions, pairs, rank_of) if n <= MAX_BRACING_ROBOTS else None
    if extra is not None:
        hint = f"add a link such as {extra[0] + 1}-{extra[1] + 1}"
    else:
        hint = "no further link raises the rank at these positions (robots on one line?): move them apart" if n <= MAX_BRACING_ROBOTS else "add links until every robot is braced (e.g. triangles)"
    r.error(
        "links",
        f"the {law.name} law's target formation is not infinitesimally {what} ({where}): its {matrix} "
        f"has rank {rank}, and {n} robots need 2N - 3 = {need} ({need - rank} short); the "
        f"formation can deform keeping {kept}",
        stmt,
        hint=hint,
    )
