"""Checks of the behaviour part of a mission: modes, transitions, guards, and the paper's limits.

- names: duplicate or reserved mode names, transitions to unknown modes (did you mean);
- structure: ``then`` after a phase that never ends, an exit on the last phase, edges out of a
  final mode, modes no transition reaches, modes with no way out that are not final;
- guards: units and ranges of every event; guards that can never fire (the obstacle sensor is
  off, a time after the end of the mission) or whose threshold lies beyond the sensor's range;
- laws: every term names a registered law (did you mean), with its registered parameters;
  at most one law per slot of eq. (12) in a mode, a law that cannot be blended alone; each
  law's own ``check`` (the paper's theorems for eq. (7)-(8) and (10), in fctl/controllers);
- events: each event's numbers against its registered ``Arg``s, its scopes, and its own
  ``check`` (guards that cannot fire, thresholds beyond the sensor's range);
- chattering: two transitions back and forth on complementary thresholds with no hysteresis,
  no dwell and no clear duration between them;
- Zeno self-loops: ``a -> a when G`` with no dwell whose guard stays true once true (re-entering a
  mode resets only its time in mode), so it fires on every tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from fctl.dsl import ast
from fctl.dsl.check import Context, check_params, value_or_none
from fctl.dsl.diagnostics import Reporter, suggest
from fctl.dsl.schema import BLEND_SPECS, law_specs
from fctl.dsl.structure import EdgeDecl, ModeDecl, edges_of, modes_of, terms_of
from fctl.dsl.values import ValueProblem, integer, number
from fctl.registry.events import FIELD_DIM, Arg, CompileContext, EventType, all_events
from fctl.registry.laws import Law, all_laws


def _elsewhere() -> dict[str, str]:
    """Which law (or the blend) has a parameter of each name, for hints."""
    out = {p: "blend" for p in BLEND_SPECS}
    for name, law in all_laws().items():
        for p in law.params:
            out.setdefault(p, name)
    return out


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
    _check_laws(modes, r, ctx)
    _check_chatter(modes, edges, r, ctx)


def resolve_mode_name(
    mission: ast.Mission, name: str, r: Reporter, where: ast.Node
) -> tuple[str, ...]:
    """The modes ``expect mode NAME`` means: the mode NAME, or every mode with that behaviour."""
    modes = modes_of(mission)
    if any(m.name == name for m in modes):
        return (name,)
    laws = all_laws()
    if name in laws or name == "blend":
        matching = tuple(
            m.name
            for m in modes
            if (name == "blend" and isinstance(m.body, ast.Blend))
            or any(t.behaviour == name for t in terms_of(m.body))
        )
        if not matching:
            r.error("expect", f"no mode of this mission has a {name} term", where)
        return matching
    hint = suggest(name, [m.name for m in modes] + list(laws))
    r.error("unknown-name", f"no mode called {name!r}", where, hint=hint or _mode_list(modes))
    return ()


def _mode_list(modes: tuple[ModeDecl, ...]) -> str:
    return "modes: " + ", ".join(m.name for m in modes)


def _check_names(modes: tuple[ModeDecl, ...], r: Reporter) -> None:
    from fctl.dsl.parse import statement_keywords

    seen: dict[str, ModeDecl] = {}
    # A law's name starts a mode's body, and `expect mode NAME` takes either: keep them apart.
    laws = set(all_laws())
    # A mode's name starts the statement of a transition (`cruise -> hold when ...`), so it may
    # not be a word that starts another statement, nor `then`, which continues a phase chain.
    # Everywhere else a mode name stands (after `mode`, `phase`, `->`, `expect mode`) the
    # parser expects a name and nothing else, so every other keyword (`column`, `final`,
    # `until`) is a good name.
    reserved = set(statement_keywords()) | {"then"}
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
            what = "continues a phase chain" if mode.name == "then" else "starts a statement"
            r.error(
                "syntax",
                f"{mode.name!r} {what} and cannot name a mode",
                mode.node,
                hint="a transition out of it would read as that statement",
            )
        elif mode.name in laws:
            r.error("syntax", f"{mode.name!r} is the name of a law and cannot name a mode", mode.node)


def _check_body(mode: ModeDecl, r: Reporter, ctx: Context) -> None:
    body = mode.body
    elsewhere = _elsewhere()
    laws = all_laws()
    if isinstance(body, ast.Blend):
        check_params(r, body.params, BLEND_SPECS, "blend", elsewhere=elsewhere)
    slots: dict[str, ast.Term] = {}
    terms = terms_of(body)
    for term in terms:
        law = laws.get(term.behaviour)
        if law is None:
            _unknown_law(term, r)
            continue
        check_params(r, term.params, law_specs(term.behaviour), term.behaviour, elsewhere=elsewhere)
        if law.slot in slots:
            r.error(
                "structure",
                f"a blend has one term of each kind; {term.behaviour} repeats {slots[law.slot].behaviour}",
                term,
                hint=f"eq. (12) mixes one avoidance, one serial and one parallel term; "
                f"both are {law.slot} terms",
            )
        slots[law.slot] = term
        if not law.blendable and len(terms) > 1:
            r.error(
                "structure",
                f"{term.behaviour} cannot be blended: it must be alone in its mode",
                term,
                hint=f"give {term.behaviour} a mode of its own",
            )
        if "obstacle" in law.needs and not ctx.obstacle_enabled:
            r.warning(
                "never-fires", f"{term.behaviour} never acts: the obstacle sensor is off", term
            )


def _unknown_law(term: ast.Term, r: Reporter) -> None:
    from fctl.dsl.parse import statement_keywords

    laws = list(all_laws())
    hint = suggest(term.behaviour, laws) or suggest(term.behaviour, statement_keywords())
    if hint is None:
        hint = "laws: " + ", ".join(laws) + "; a law of your own is loaded with 'use \"file.py\"'"
    r.error("unknown-name", f"unknown law {term.behaviour!r}", term, hint=hint)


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
            if word.text in all_laws():
                hint = f"{word.text} is a law, and a mode cannot be named after a law"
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


@dataclass
class EventCheck:
    """What an event's ``check`` hook sees: its node, its SI numbers, the mission's context."""

    node: ast.Event
    kind: EventType
    value: Any
    duration: float | None
    ctx: Context
    reporter: Reporter

    def warning(self, code: str, message: str, where: ast.Node | None = None, hint: str | None = None) -> None:
        self.reporter.warning(code, message, where or self.node, hint=hint)

    def error(self, code: str, message: str, where: ast.Node | None = None, hint: str | None = None) -> None:
        self.reporter.error(code, message, where or self.node, hint=hint)

    def needs_obstacle_sensor(self) -> bool:
        """Whether the obstacle sensor is on; warns that the event never fires when it is off."""
        if self.ctx.obstacle_enabled:
            return True
        label = self.kind.args["value"].label if "value" in self.kind.args else self.kind.name
        self.warning("never-fires", f"'{label}' depends on the obstacle sensor, which is off")
        return False


def _check_event(ev: ast.Event, r: Reporter, ctx: Context) -> None:
    kind = all_events().get(ev.kind)
    if kind is None:  # only a tree made in code can hold one; the parser knows no other
        r.error("unknown-name", f"unknown event {ev.kind!r}", ev)
        return
    if ev.scope != "self" and ev.scope not in kind.scopes:
        r.error(
            "syntax",
            f"'{ev.scope}' has no meaning for a {kind.noun} event",
            ev,
            hint=kind.scope_hint or None,
        )
    if "field" in kind.written.slots and not _known_field(ev, r, ctx):
        return
    numbers = {f: _event_number(r, kind, f, getattr(ev, f), ctx.sensor_fields.get(_field_of(ev), "none")) for f in ("value", "duration", "hysteresis")}
    if kind.check is not None:
        kind.check(EventCheck(ev, kind, numbers["value"], numbers["duration"], ctx, r))


def _field_of(ev: ast.Event) -> str:
    return ev.field.text if ev.field is not None else ""


def _known_field(ev: ast.Event, r: Reporter, ctx: Context) -> bool:
    """Whether the field an event reads is one of the mission's sensor instances' fields."""
    name = _field_of(ev)
    if name in ctx.sensor_fields:
        return True
    where: ast.Node = ev.field if ev.field is not None else ev
    known = ", ".join(ctx.sensor_fields) or "none: fit one with 'sensor NAME = KIND ...'"
    r.error("unknown-name", f"no sensor field {name!r} in this mission (fields: {known})", where, hint=suggest(name, ctx.sensor_fields))
    return False


def _event_number(r: Reporter, kind: EventType, field: str, node: ast.Quantity | None, field_dim: str = "none") -> Any:
    if node is None:
        return None
    arg = kind.args.get(field)
    if arg is None:  # a tree made in code; the grammar writes only declared slots
        r.error("syntax", f"event {kind.name!r} takes no {field}", node)
        return None
    label = arg.label or kind.name
    if arg.integer:
        return value_or_none(r, integer, label, node, arg.rule)
    return value_or_none(r, number, label, node, field_dim if arg.dim == FIELD_DIM else arg.dim, arg.rule)


def event_numbers(ev: ast.Event, ctx: CompileContext) -> tuple[float, float, float]:
    """The model's SI (value, duration, hysteresis) of a checked event (its defaults filled).

    Raises ValueProblem for a value that does not check.
    """
    kind = all_events()[ev.kind]
    given: dict[str, Any] = {}
    for field in ("value", "duration", "hysteresis"):
        node = getattr(ev, field)
        arg = kind.args.get(field)
        if node is not None and arg is not None:
            dim = ctx.field_dims.get(_field_of(ev), "none") if arg.dim == FIELD_DIM else arg.dim
            given[field] = integer(node, arg.rule) if arg.integer else number(node, dim, arg.rule)
    hysteresis = float(given.get("hysteresis", _default(kind.args.get("hysteresis"), ctx, 0.0)))
    if kind.compile is not None:
        value, duration = kind.compile(given, ctx)
        return float(value), float(duration), hysteresis
    value = given.get("value", _default(kind.args.get("value"), ctx, 0.0))
    duration = given.get("duration", _default(kind.args.get("duration"), ctx, 0.0))
    return float(value), float(duration), hysteresis


def _default(arg: Arg | None, ctx: CompileContext, fallback: float) -> float:
    if arg is None or arg.default is None:
        return fallback
    return float(arg.default(ctx)) if callable(arg.default) else float(arg.default)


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


@dataclass
class TermCheck:
    """What a law's ``check`` hook sees: one term of one mode and the mission's context."""

    term: ast.Term
    law: Law
    ctx: Context
    reporter: Reporter

    def values(self, name: str) -> list[float]:
        """The SI values a parameter takes in the term (both ends of a ramp, or the default)."""
        for p in self.term.params:
            if p.name != name:
                continue
            dim = self.law.params[name].dim
            try:
                if isinstance(p.value, ast.RampValue):
                    return [number(p.value.start, dim), number(p.value.end, dim)]
                if isinstance(p.value, ast.Quantity):
                    return [number(p.value, dim)]
            except ValueProblem:
                return []
            return []
        return [self.law.defaults[name]] if name in self.law.defaults else []

    def warning(self, code: str, message: str, hint: str | None = None) -> None:
        self.reporter.warning(code, message, self.term, hint=hint)


def _check_laws(modes: tuple[ModeDecl, ...], r: Reporter, ctx: Context) -> None:
    """Each law's own static checks (the paper's theorems for its laws)."""
    laws = all_laws()
    for mode in modes:
        for term in terms_of(mode.body):
            law = laws.get(term.behaviour)
            if law is not None and law.check is not None:
                law.check(TermCheck(term, law, ctx, r))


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

    kind = all_events().get(guard.kind)
    if kind is None or kind.threshold is None:
        return None
    try:
        value, hold, hyst = event_numbers(guard, CompileContext(ctx.obstacle_range, ctx.sensor_fields))
    except ValueProblem:
        value = hold = hyst = math.nan
    quantity, below = kind.threshold
    t = _Threshold(quantity, below, value, hyst, hold, guard)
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


def _waits_in_mode(guard: ast.Guard) -> bool:
    """Whether the guard can only be true after some time in the mode (``in mode for T`` is
    a conjunct of it), which a self-loop's re-entry resets: such a loop fires every T, not
    every tick."""
    if isinstance(guard, ast.AllOf):
        return any(_waits_in_mode(p) for p in guard.parts)
    if isinstance(guard, ast.AnyOf):
        return all(_waits_in_mode(p) for p in guard.parts)
    return isinstance(guard, ast.Event) and guard.kind == "in_mode"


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

    for edge in edges:
        if edge.source == edge.target and not has_dwell(edge.source) and not _waits_in_mode(edge.guard):
            r.warning(
                "zeno",
                f"'{edge.source} -> {edge.source}' fires on every tick while its guard holds "
                "(Zeno): re-entering a mode resets only its time in mode",
                edge.node,
                hint=f"give '{edge.source}' a dwell, add 'and in mode for T' to the guard, or remove the edge",
            )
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
