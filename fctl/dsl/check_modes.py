"""Checks of the behaviour part of a mission: modes, transitions, guards, and the paper's limits.

- names: duplicate or reserved mode names, transitions to unknown modes (did you mean);
- structure: ``then`` after a phase that never ends, an exit on the last phase, edges out of a
  final mode, modes no transition reaches, modes with no way out that are not final;
- guards: units and ranges of every event; guards that can never fire (the obstacle sensor is
  off, a time after the end of the mission) or whose threshold lies beyond the sensor's range;
- the paper's theorems: parallel tracking, eq. (7)-(8), converges only while the leader turns
  towards the followers' side (Theorems 1-2: omega > 0 for beta0 = +90deg, omega < 0 for
  -90deg); driving straight it keeps only a bounded error (Theorem 3). Eq. (10) needs the
  leader to move and its turning to die out (Proposition 2);
- chattering: two transitions back and forth on complementary thresholds with no hysteresis,
  no dwell and no clear duration between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fctl.automaton.model import BEHAVIOUR_PARAMS, BEHAVIOURS
from fctl.dsl import ast
from fctl.dsl.check import Context, check_params, value_or_none
from fctl.dsl.diagnostics import Reporter, suggest
from fctl.dsl.schema import BEHAVIOUR_SPECS, BLEND_SPECS, EVENT_VALUE_DIM
from fctl.dsl.structure import EdgeDecl, ModeDecl, edges_of, modes_of, terms_of
from fctl.dsl.values import ValueProblem, integer, number

_ELSEWHERE = {p: "blend" for p in BLEND_SPECS} | {
    p: b for b, ps in BEHAVIOUR_SPECS.items() for p in ps
}
_SIDE_TEXT = {1.0: "+90deg", -1.0: "-90deg"}


def check_modes(mission: ast.Mission, r: Reporter, ctx: Context) -> None:
    modes = modes_of(mission)
    edges = edges_of(mission)
    if not modes:
        r.error(
            "structure",
            "the mission has no behaviour",
            mission.span,
            hint="add a phase, e.g. 'serial d0=0.8' or 'parallel d0=0.8 until obstacle then serial'",
        )
        return
    _check_names(modes, r)
    for mode in modes:
        _check_body(mode, r, ctx)
        if mode.dwell is not None:
            value_or_none(r, number, f"{mode.name} dwell", mode.dwell, "time", "nonnegative")
    _check_chains(mission, r)
    known = {m.name: m for m in modes}
    for edge in edges:
        _check_edge(edge, known, r)
        _check_guard(edge.guard, r, ctx)
    _check_reachability(modes, edges, r)
    _check_theorems(modes, r, ctx)
    _check_chatter(modes, edges, r, ctx)


def resolve_mode_name(
    mission: ast.Mission, name: str, r: Reporter, where: ast.Node
) -> tuple[str, ...]:
    """The modes ``expect mode NAME`` means: the mode NAME, or every mode with that behaviour."""
    modes = modes_of(mission)
    if any(m.name == name for m in modes):
        return (name,)
    if name in BEHAVIOURS or name == "blend":
        matching = tuple(
            m.name
            for m in modes
            if (name == "blend" and isinstance(m.body, ast.Blend))
            or any(t.behaviour == name for t in terms_of(m.body))
        )
        if not matching:
            r.error("expect", f"no mode of this mission has a {name} term", where)
        return matching
    hint = suggest(name, [m.name for m in modes] + list(BEHAVIOURS))
    r.error("unknown-name", f"no mode called {name!r}", where, hint=hint or _mode_list(modes))
    return ()


def _mode_list(modes: tuple[ModeDecl, ...]) -> str:
    return "modes: " + ", ".join(m.name for m in modes)


def _check_names(modes: tuple[ModeDecl, ...], r: Reporter) -> None:
    from fctl.dsl.parse import reserved_words

    seen: dict[str, ModeDecl] = {}
    # Behaviour names start a mode's body, so an edge 'parallel -> x' would be read as one.
    reserved = reserved_words() | {"serial", "parallel", "parallel10", "avoid", "blend"}
    for mode in modes:
        if mode.name in seen:
            first = seen[mode.name].span.line
            r.error(
                "duplicate",
                f"two modes are called {mode.name!r}",
                mode.node,
                hint=f"first at line {first}",
            )
        else:
            seen[mode.name] = mode
        if mode.name in reserved:
            r.error("syntax", f"{mode.name!r} is a keyword and cannot name a mode", mode.node)


def _check_body(mode: ModeDecl, r: Reporter, ctx: Context) -> None:
    body = mode.body
    if isinstance(body, ast.Blend):
        check_params(r, body.params, BLEND_SPECS, "blend", elsewhere=_ELSEWHERE)
        kinds: dict[str, ast.Term] = {}
        for term in body.terms:
            kind = "parallel" if term.behaviour in ("parallel", "parallel10") else term.behaviour
            if kind in kinds:
                r.error(
                    "structure",
                    f"a blend has one term of each kind; {term.behaviour} repeats {kinds[kind].behaviour}",
                    term,
                    hint="eq. (12) mixes one avoidance, one serial and one parallel term",
                )
            kinds[kind] = term
    for term in terms_of(body):
        check_params(
            r, term.params, BEHAVIOUR_SPECS[term.behaviour], term.behaviour, elsewhere=_ELSEWHERE
        )
        if term.behaviour == "avoid" and not ctx.obstacle_enabled:
            r.warning("never-fires", "avoidance never acts: the obstacle sensor is off", term)


def _check_chains(mission: ast.Mission, r: Reporter) -> None:
    for stmt in mission.statements:
        if not isinstance(stmt, ast.Chain):
            continue
        last = len(stmt.phases) - 1
        for i, phase in enumerate(stmt.phases):
            if phase.final and phase.exit is not None:
                r.error(
                    "structure",
                    "a final phase has no exit",
                    phase.exit,
                    hint="remove 'final' or the exit",
                )
            if i < last and phase.exit is None:
                r.error(
                    "structure",
                    "this phase never ends, so the 'then' after it is never taken",
                    phase,
                    hint="end it with 'until EVENT' or 'for T'",
                )
            if i == last and phase.exit is not None:
                r.error(
                    "structure",
                    "the last phase has an exit but no phase follows it",
                    phase.exit,
                    hint="add 'then BEHAVIOUR ...', or remove the exit",
                )


def _check_edge(edge: EdgeDecl, known: dict[str, ModeDecl], r: Reporter) -> None:
    if not isinstance(edge.node, ast.EdgeStmt):
        return
    for word in (edge.node.source, edge.node.target):
        if word.text not in known:
            hint = suggest(word.text, known) or _mode_list(tuple(known.values()))
            r.error("unknown-name", f"no mode called {word.text!r}", word, hint=hint)
    source = known.get(edge.source)
    if source is not None and source.final:
        r.error("structure", f"mode {edge.source!r} is final: no transition leaves it", edge.node)
    if edge.priority is not None:
        value_or_none(r, integer, "priority", edge.priority, "any")


def _check_guard(guard: ast.Guard, r: Reporter, ctx: Context) -> None:
    if isinstance(guard, ast.NotG):
        _check_guard(guard.part, r, ctx)
    elif isinstance(guard, (ast.AllOf, ast.AnyOf)):
        for part in guard.parts:
            _check_guard(part, r, ctx)
    else:
        _check_event(guard, r, ctx)


def _check_event(ev: ast.Event, r: Reporter, ctx: Context) -> None:
    k = ev.kind
    if ev.scope != "self" and k in ("time", "in_mode", "waypoint"):
        what = {"time": "time", "in_mode": "time in mode", "waypoint": "waypoint"}[k]
        hint = (
            "waypoints are always the leader's"
            if k == "waypoint"
            else "every robot shares the mission clock"
        )
        r.error("syntax", f"'{ev.scope}' has no meaning for a {what} event", ev, hint=hint)
    dim = EVENT_VALUE_DIM.get(k)
    value = None
    if ev.value is not None and dim is not None:
        if k == "waypoint":
            value = value_or_none(r, integer, "waypoint", ev.value, "index")
        else:
            rule = "nonnegative" if k == "time" else "positive"
            value = value_or_none(r, number, _event_word(k), ev.value, dim, rule)
    duration = None
    if ev.duration is not None:
        duration = value_or_none(r, number, "clear ... for", ev.duration, "time", "nonnegative")
    if ev.hysteresis is not None:
        value_or_none(r, number, "hysteresis", ev.hysteresis, "length", "nonnegative")
    if k in ("obstacle", "clear"):
        if not ctx.obstacle_enabled:
            r.warning(
                "never-fires",
                f"'{_event_word(k)}' depends on the obstacle sensor, which is off",
                ev,
            )
        elif value is not None and value > ctx.obstacle_range:
            if k == "obstacle":
                message = (
                    f"'obstacle within {value:g}' reaches beyond the obstacle sensor's range "
                    f"({ctx.obstacle_range:g} m): it fires on any hit, as 'obstacle' would"
                )
            else:
                message = (
                    f"'clear of {value:g}' reaches beyond the obstacle sensor's range "
                    f"({ctx.obstacle_range:g} m): no sensor reading can tell it is clear that far"
                )
            r.warning(
                "guard-range",
                message,
                ev.value or ev,
                hint="lower the threshold or raise 'obstacle range=...'",
            )
    if k == "time" and value is not None and value > ctx.duration:
        r.warning(
            "never-fires",
            f"time >= {value:g} s never comes: the mission ends at {ctx.duration:g} s",
            ev,
        )
    if k == "in_mode" and value is not None and value >= ctx.duration:
        r.warning(
            "never-fires",
            f"{value:g} s in a mode never passes: the mission lasts {ctx.duration:g} s",
            ev,
        )
    if k == "clear" and duration is not None and duration >= ctx.duration:
        r.warning(
            "never-fires",
            f"clear for {duration:g} s never passes: the mission lasts {ctx.duration:g} s",
            ev,
        )
    if k == "waypoint":
        if ctx.waypoints is None:
            r.error(
                "leader",
                "a waypoint event needs a leader with waypoints",
                ev,
                hint="add 'leader waypoints (x, y), ...'",
            )
        elif value is not None and value > ctx.waypoints:
            r.error(
                "leader",
                f"waypoint {value} does not exist: the leader has {ctx.waypoints}",
                ev.value or ev,
            )


def _event_word(kind: str) -> str:
    return {"obstacle": "obstacle within", "clear": "clear of", "in_mode": "in mode for"}.get(
        kind, kind
    )


def _check_reachability(
    modes: tuple[ModeDecl, ...], edges: tuple[EdgeDecl, ...], r: Reporter
) -> None:
    names = {m.name for m in modes}
    out: dict[str, list[str]] = {m.name: [] for m in modes}
    for e in edges:
        if e.source in names and e.target in names:
            out[e.source].append(e.target)
    reached = {modes[0].name}
    stack = [modes[0].name]
    while stack:
        for nxt in out[stack.pop()]:
            if nxt not in reached:
                reached.add(nxt)
                stack.append(nxt)
    warned: set[str] = set()
    for m in modes:
        if m.name in warned:
            continue
        warned.add(m.name)
        if m.name not in reached:
            r.warning(
                "unreachable",
                f"mode {m.name!r} is never entered: no transition from {modes[0].name!r} leads to it",
                m.node,
                hint=f"add an edge 'SOURCE -> {m.name} when EVENT'",
            )
        elif not out[m.name] and not m.final:
            r.warning(
                "no-exit",
                f"mode {m.name!r} has no way out and is not final",
                m.node,
                hint=f"mark it final, or add an edge '{m.name} -> OTHER when EVENT'",
            )


# ---- the paper's theorems ---------------------------------------------------------------------


def _param_values(term: ast.Term, name: str) -> list[float]:
    """The SI values a parameter takes in a term (both ends of a ramp, or the default)."""
    for p in term.params:
        if p.name != name:
            continue
        dim = BEHAVIOUR_SPECS[term.behaviour][name].dim
        try:
            if isinstance(p.value, ast.RampValue):
                return [number(p.value.start, dim), number(p.value.end, dim)]
            if isinstance(p.value, ast.Quantity):
                return [number(p.value, dim)]
        except ValueProblem:
            return []
        return []
    return [BEHAVIOUR_PARAMS[term.behaviour][name]]


def _check_theorems(modes: tuple[ModeDecl, ...], r: Reporter, ctx: Context) -> None:
    for mode in modes:
        for term in terms_of(mode.body):
            if term.behaviour == "parallel":
                _check_parallel(term, r, ctx)
            elif term.behaviour == "parallel10":
                _check_parallel10(term, r, ctx)


def _check_parallel(term: ast.Term, r: Reporter, ctx: Context) -> None:
    sides = {math.copysign(1.0, b) for b in _param_values(term, "beta0") if b != 0.0}
    if ctx.waypoints is not None:
        r.warning(
            "theorem",
            "parallel tracking behind a waypoint leader: its turn rate changes sign, and "
            "eq. (7)-(8) converge only while it turns towards the followers' side (Theorems 1-2)",
            term,
            hint="the error stays bounded at best; check it with 'expect error < ...'",
        )
        return
    for side in sorted(sides):
        side_text = _SIDE_TEXT[side]
        wrong = [s for s in ctx.segments if s.omega * side < 0.0]
        straight = [s for s in ctx.segments if s.omega == 0.0]
        want = "omega > 0" if side > 0 else "omega < 0"
        if wrong:
            s = wrong[0]
            r.warning(
                "theorem",
                f"parallel tracking with beta0={side_text} while the leader turns omega={s.omega:g} rad/s "
                f"(from t={s.t:g} s) is outside Theorems 1-2, which need {want} on this side: "
                "the formation may diverge",
                term,
                hint=f"put the followers on the other side (beta0={_SIDE_TEXT[-side]}) or use serial tracking",
            )
        elif straight:
            s = straight[0]
            r.warning(
                "theorem",
                f"parallel tracking with beta0={side_text} behind a leader driving straight "
                f"(omega=0 from t={s.t:g} s) keeps only a bounded error (Theorem 3); "
                f"convergence (Theorems 1-2) needs {want}",
                term,
                hint="parallel10 (eq. (10), Proposition 2) converges for a straight leader",
            )
        # A leader turning in place (v = 0, omega != 0) is still stabilised (Theorem 1 needs only
        # omega > 0); a parked or reversing one is not.
        slow = [s for s in ctx.segments if s.v < 0.0 or (s.v == 0.0 and s.omega == 0.0)]
        if slow:
            r.warning(
                "theorem",
                f"parallel tracking needs a moving leader; it has v={slow[0].v:g} m/s, omega={slow[0].omega:g} rad/s from t={slow[0].t:g} s",
                term,
                hint="a parallel formation cannot stand still (the paper, Sect. 1)",
            )


def _check_parallel10(term: ast.Term, r: Reporter, ctx: Context) -> None:
    if ctx.segments:
        slow = [s for s in ctx.segments if s.v <= 0.0]
        if slow:
            r.warning(
                "theorem",
                f"eq. (10) needs the leader's speed bounded away from 0 (Proposition 2); "
                f"it has v={slow[0].v:g} m/s from t={slow[0].t:g} s",
                term,
            )
        last = ctx.segments[-1]
        if last.omega != 0.0:
            r.warning(
                "theorem",
                f"eq. (10) needs the leader's turning to die out (Proposition 2: the integral of "
                f"omega^2 is finite), but it turns omega={last.omega:g} rad/s for ever from t={last.t:g} s",
                term,
                hint="parallel (eq. (7)-(8)) converges for a leader turning at a constant rate",
            )
    if 0.0 in _param_values(term, "c2"):
        r.warning(
            "theorem",
            "c2=0 is allowed by Proposition 2, but the linearised closed loop then has a zero "
            "eigenvalue (an along-track offset is never corrected): choose c2 > 0",
            term,
            hint="derivation in docs/paper-notes.md",
        )


# ---- chattering -------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Threshold:
    """A guard read as 'quantity below/at-or-above a threshold' (for the chatter check)."""

    quantity: str  # obstacle, error, lost
    below: bool  # true while the quantity is below the threshold (obstacle near, converged)
    threshold: float
    hysteresis: float
    hold: float  # clear ... for T: the condition must hold this long
    event: ast.Event


def _threshold(guard: ast.Guard, ctx: Context) -> _Threshold | None:
    negated = False
    while isinstance(guard, ast.NotG):
        negated = not negated
        guard = guard.part
    if not isinstance(guard, ast.Event):
        return None

    def q(node: ast.Quantity | None, default: float, dim: str = "length") -> float:
        if node is None:
            return default
        try:
            return number(node, dim)
        except ValueProblem:
            return math.nan

    k = guard.kind
    hyst = q(guard.hysteresis, 0.0)
    if k == "obstacle":
        t = _Threshold("obstacle", True, q(guard.value, ctx.obstacle_range), hyst, 0.0, guard)
    elif k == "clear":
        hold = q(guard.duration, 0.0, "time")
        t = _Threshold("obstacle", False, q(guard.value, ctx.obstacle_range), hyst, hold, guard)
    elif k == "converged":
        t = _Threshold("error", True, q(guard.value, 0.05), hyst, 0.0, guard)
    elif k in ("lost", "found"):
        t = _Threshold("lost", k == "lost", 0.5, 0.0, 0.0, guard)
    else:
        return None
    return (
        t
        if not negated
        else _Threshold(t.quantity, not t.below, t.threshold, t.hysteresis, t.hold, guard)
    )


def _chatters(into: _Threshold, back: _Threshold) -> bool:
    """Whether leaving on ``into`` and returning on ``back`` leaves no band between them."""
    if into.quantity != back.quantity or into.below == back.below or back.hold > 0 or into.hold > 0:
        return False
    if into.quantity == "lost":
        return True  # nothing separates losing a target from finding it again but time
    if into.event == back.event:
        return into.hysteresis == 0.0  # one latched event: its hysteresis is the band
    near, far = (into, back) if into.below else (back, into)
    # 'near' is true below its threshold (latched up to threshold + hysteresis); 'far' becomes
    # true at or above its threshold + hysteresis. A band exists only if far starts above near.
    start_far = far.threshold + far.hysteresis
    if near.hysteresis == 0.0:
        return start_far <= near.threshold
    return start_far < near.threshold + near.hysteresis


def _stays_true(guard: ast.Guard) -> bool:
    """'time >= T': once true, true for the rest of the run (two of them make a pair that
    switches back and forth on every tick from the later T on)."""
    return isinstance(guard, ast.Event) and guard.kind == "time"


def _check_chatter(
    modes: tuple[ModeDecl, ...], edges: tuple[EdgeDecl, ...], r: Reporter, ctx: Context
) -> None:
    dwell = {m.name: m.dwell for m in modes}

    def has_dwell(name: str) -> bool:
        node = dwell.get(name)
        if ctx.default_dwell > 0:
            return True
        try:
            return node is not None and number(node, "time") > 0.0
        except ValueProblem:
            return True

    for i, a in enumerate(edges):
        for b in edges[i + 1 :]:
            if a.source != b.target or a.target != b.source or a.source == a.target:
                continue
            if has_dwell(a.source) or has_dwell(a.target):
                continue
            ta, tb = _threshold(a.guard, ctx), _threshold(b.guard, ctx)
            both_timed = _stays_true(a.guard) and _stays_true(b.guard)
            if not both_timed and (ta is None or tb is None or not _chatters(ta, tb)):
                continue
            r.warning(
                "chatter",
                f"'{a.source}' and '{a.target}' can switch back and forth on every tick: "
                "nothing separates the two guards",
                b.node,
                hint="add hysteresis to the threshold, a dwell to a mode, or a duration ('clear for 1s')",
            )
