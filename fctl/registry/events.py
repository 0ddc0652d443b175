"""The event registry: every atomic guard a transition may use, the built-ins and a user's alike.

An event is registered once, under a unique name (its ``kind``), with everything the language
and the automaton need to know about it:

- ``syntax``: how a mission writes it, one or more templates spliced into the mission grammar
  (``fctl.registry.syntax``): ``"obstacle [within {value}] [hysteresis {hysteresis}]"``. Words
  are keywords, ``{value}``, ``{duration}`` and ``{hysteresis}`` are numbers with units,
  ``{cmp}`` a comparison (``<``, ``>=`` ...; handed to ``validate``), ``{field}`` a registered
  sensor's field (``gps.x``; the model event's ``field``), ``[...]`` is optional and
  ``(a | b)`` a choice. ``written`` is the canonical template ``fctl fmt`` writes (the first
  syntax by default).
- ``value``, ``duration``, ``hysteresis``: the ``Arg`` of each number it is written with
  (dimension, range rule, default, the label messages use). A ``hysteresis`` widens the
  threshold once the event is true; the event's own ``evaluate`` applies it (``latch``).
- ``evaluate(ctx: EventContext) -> (N,) bool``: the pure, vectorised test on one tick's
  ``fctl.automaton.step.GuardInputs``; it must not loop over robots. A user's event reads
  read-only views (``ctx.obs``, ``in_mode``, ``latch``; a write raises), and whatever its
  ``evaluate`` or ``logged`` raises fails the run as the event's ``UserCodeError``
  (``fctl.registry.usercode``).
- ``describe``: the text events.jsonl, summaries and graphs show (a ``str.format`` template
  over the SI ``value``, ``duration`` and ``hysteresis``, or a function of the model event).
- ``logged(ctx, i) -> dict``: the values recorded with a transition it fired (robot ``i``).
- optional hooks: ``validate`` (a written form that parses but means nothing), ``check``
  (warnings and errors of ``fctl check``, with the mission's context), ``compile`` (written
  numbers -> the model's SI value and duration, when ``Arg`` defaults do not say it).
- ``scopes``: the prefixes it accepts (``leader``, ``any``); ``scope_hint`` explains a refusal.
  ``source="leader"``: only the leader observes it; every robot learns it through the
  formation, one hop delay per hop (waypoints).
- ``threshold``: ``(quantity, below)`` when the event is a threshold on a measured quantity,
  so that ``fctl check`` can find two transitions chattering on complementary thresholds.
- ``needs_target``: the event judges the robot's target (its ``d``, ``beta``, ``gamma``,
  ``lost`` or ``position_error``), so it is false for a robot without a target (the leader).
  A robot without a target observes ``d = beta = gamma = 0``, ``lost`` false and
  ``position_error`` 0: a "gap below 1.2" would otherwise fire for the leader at once. The
  default is False (the event is evaluated for every robot, as the built-in ones are): an
  event on the obstacle, the time or the mode must reach the leader too, and the registry
  cannot tell which quantities an event reads.
- ``own_rows=True``: robot i's value (and what ``evaluate`` keeps in ``ctx.memory``) is a
  function of row i of the inputs and the clock alone, never of other robots' rows. Runs of a
  group whose guards all promise it (scope ``self``) share one kernel call
  (``fctl.engine.stacked``); the default (False) steps such a group one run at a time.
- ``stateless=True``: its value on a tick reads only that tick's inputs, never ``ctx.latch``
  or ``ctx.memory``, so a tick on which no robot is in a mode with an edge it guards may leave
  it unevaluated (scope ``self`` only: a relayed event keeps its history). The default (False)
  evaluates it every tick.
- ``compilable=True``: the compiled step (``fctl.fast.guards``, used with the numba twins) has a
  twin of ``evaluate`` under this name, listed in ``fctl.automaton.compiled.OPCODES``, that
  computes the same values bit for bit; an automaton whose events are all compilable and of
  scope ``self`` evaluates its guards and picks its transitions in one compiled call. Only
  built-in kinds have twins; a user's event steps its automaton in Python (the default, False).

The built-in events live in ``fctl.events``, one module each, registered exactly like this;
the registry imports every module of that package on first use.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from fctl.registry.laws import valid_name
from fctl.registry.syntax import SyntaxTemplate, parse_template
from fctl.registry.table import Registry, RegistryError

if TYPE_CHECKING:
    from fctl.automaton.model import Event
    from fctl.automaton.step import GuardInputs

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]
FIELDS = ("value", "duration", "hysteresis")
SCOPES = ("leader", "any")


@dataclass(frozen=True)
class Arg:
    """One number an event is written with.

    ``default``: the SI value when it is not written (a number, or a function of the
    ``CompileContext``); None: it must be written. ``integer``: a whole number without unit.
    ``label``: how messages name it (``obstacle within must be positive``).
    """

    dim: str = "none"
    rule: str = "any"
    default: float | Callable[[CompileContext], float] | None = None
    integer: bool = False
    label: str = ""
    doc: str = ""


@dataclass(frozen=True)
class CompileContext:
    """What compiling an event may depend on besides its own numbers: the obstacle sensor's
    range and the dimension of every field of the mission's registered sensors (``gps.x``:
    ``length``), which an ``Arg`` of dimension ``FIELD_DIM`` takes."""

    obstacle_range: float
    field_dims: Mapping[str, str] = field(default_factory=dict)


# An Arg's dimension that is the dimension of the field the event reads (``reading {field}``).
FIELD_DIM = "field"


@dataclass
class EventContext:
    """What one event's evaluation sees on one tick, for all N robots.

    ``latch`` is the event's own value on the previous tick (false before the first), which a
    threshold with hysteresis needs; ``memory`` holds per-robot arrays the event keeps between
    ticks (created by the event itself, e.g. ``ctx.memory.setdefault("since", ...)``).
    """

    event: Event
    obs: GuardInputs
    in_mode: FloatArray  # seconds each robot has spent in its current mode
    latch: BoolArray
    memory: dict[str, Any]

    @property
    def n(self) -> int:
        return len(self.latch)

    @property
    def t(self) -> float:
        return self.obs.t


EventFunction = Callable[[EventContext], BoolArray]
Logged = Callable[[EventContext, int], Mapping[str, Any]]
Validate = Callable[[Mapping[str, Any]], "tuple[str, str | None] | None"]


@dataclass(frozen=True)
class EventType:
    """A registered event: its syntax, numbers, evaluation, text and logged values."""

    name: str
    evaluate: EventFunction
    syntax: tuple[SyntaxTemplate, ...]
    written: SyntaxTemplate
    args: Mapping[str, Arg]
    describe_with: str | Callable[[Event], str]
    logged: Logged | None = None
    validate: Validate | None = None
    check: Callable[[Any], None] | None = None
    compile: Callable[[Mapping[str, Any], CompileContext], tuple[float, float]] | None = None
    scopes: tuple[str, ...] = SCOPES
    scope_hint: str = ""
    noun: str = ""
    source: Literal["robot", "leader"] = "robot"
    threshold: tuple[str, bool] | None = None
    doc: str = ""
    origin: str = ""
    builtin: bool = False
    needs_target: bool = False
    # Robot i's value reads only row i of the guard inputs (and the shared clock): see
    # the module docstring.
    own_rows: bool = False
    # Its value reads only the tick's inputs (no latch, no memory): see the module docstring.
    stateless: bool = False
    # The compiled step has its twin (fctl.automaton.compiled.OPCODES): see the module docstring.
    compilable: bool = False

    def describe(self, event: Event) -> str:
        """The event as text, without scope and hysteresis (``describe_guard`` adds those)."""
        if callable(self.describe_with):
            return self.describe_with(event)
        return self.describe_with.format(
            value=event.value, duration=event.duration, hysteresis=event.hysteresis
        )


BUILTIN_PACKAGE = "fctl.events"
_EVENTS: Registry[EventType] = Registry("event", BUILTIN_PACKAGE)


def register_event(
    name: str,
    *,
    syntax: str | tuple[str, ...],
    describe: str | Callable[[Event], str],
    value: Arg | None = None,
    duration: Arg | None = None,
    hysteresis: Arg | None = None,
    written: str | None = None,
    logged: Logged | None = None,
    validate: Validate | None = None,
    check: Callable[[Any], None] | None = None,
    compile: Callable[[Mapping[str, Any], CompileContext], tuple[float, float]] | None = None,
    scopes: tuple[str, ...] = SCOPES,
    scope_hint: str = "",
    noun: str = "",
    source: Literal["robot", "leader"] = "robot",
    threshold: tuple[str, bool] | None = None,
    doc: str = "",
    needs_target: bool = False,
    own_rows: bool = False,
    stateless: bool = False,
    compilable: bool = False,
) -> Callable[[EventFunction], EventFunction]:
    """Decorator registering ``fn`` as the event ``name``; see the module docstring."""

    def decorate(fn: EventFunction) -> EventFunction:
        origin, builtin = _EVENTS.origin_of(fn)
        if not isinstance(name, str) or not valid_name(name):
            raise RegistryError(f"an event name must be a letter or _ followed by letters, digits or _, got {name!r}")
        texts = (syntax,) if isinstance(syntax, str) else tuple(syntax)
        if not texts:
            raise RegistryError(f"event {name!r}: give at least one syntax")
        args = {k: a for k, a in (("value", value), ("duration", duration), ("hysteresis", hysteresis)) if a is not None}
        try:
            templates = tuple(parse_template(t) for t in texts)
            canonical = parse_template(written) if written is not None else templates[0]
        except ValueError as err:
            raise RegistryError(f"event {name!r}: {err}") from None
        for template in (*templates, canonical):
            unknown = template.slots - set(args) - {"cmp", "field"}
            if unknown:
                raise RegistryError(
                    f"event {name!r}: its syntax names {sorted(unknown)} without declaring them "
                    f"(pass value=Arg(...), duration=Arg(...) or hysteresis=Arg(...))"
                )
        bad_scopes = set(scopes) - set(SCOPES)
        if bad_scopes:
            raise RegistryError(f"event {name!r}: unknown scopes {sorted(bad_scopes)}; known: {', '.join(SCOPES)}")
        if source not in ("robot", "leader"):
            raise RegistryError(f"event {name!r}: source must be 'robot' or 'leader', got {source!r}")
        if not isinstance(needs_target, bool):
            raise RegistryError(f"event {name!r}: needs_target must be True or False, got {needs_target!r}")
        if not isinstance(own_rows, bool) or (own_rows and source == "leader"):
            raise RegistryError(f"event {name!r}: own_rows must be True or False, and False for an event the leader observes for all, got {own_rows!r}")
        if not isinstance(stateless, bool):
            raise RegistryError(f"event {name!r}: stateless must be True or False, got {stateless!r}")
        if compilable is not False:
            from fctl.automaton.compiled import OPCODES  # the compiled step's table (no numba)

            _EVENTS.check_compilable(name, compilable, builtin, OPCODES, "fctl.automaton.compiled")
        if needs_target and source == "leader":
            raise RegistryError(f"event {name!r}: only the leader observes it (source='leader'), and the leader has no target: needs_target=True cannot hold")
        _EVENTS.check_free(name, origin, builtin)
        _EVENTS.put(name, EventType(
            name=name,
            evaluate=fn,
            syntax=templates,
            written=canonical,
            args=args,
            describe_with=describe,
            logged=logged,
            validate=validate,
            check=check,
            compile=compile,
            scopes=tuple(scopes),
            scope_hint=scope_hint,
            noun=noun or name,
            source=source,
            threshold=threshold,
            doc=doc or (fn.__doc__ or "").strip().split("\n")[0],
            origin=origin,
            builtin=builtin,
            needs_target=needs_target,
            own_rows=own_rows,
            stateless=stateless,
            compilable=compilable,
        ))  # fmt: skip
        return fn

    return decorate


def get_event(name: str) -> EventType:
    return _EVENTS.get(name)


def event_names() -> list[str]:
    return _EVENTS.names()


def all_events() -> Mapping[str, EventType]:
    return _EVENTS.all()


def unregister_event(name: str) -> None:
    """Remove a user's event (tests and notebooks re-registering one); built-ins stay."""
    _EVENTS.unregister(name)


def obstacle_sensor_range(ctx: CompileContext) -> float:
    """The default threshold of an obstacle event written without one: the sensor's range."""
    return ctx.obstacle_range


def logged_obstacle(ctx: EventContext, i: int) -> dict[str, Any]:
    """What an obstacle event logs when it fires: robot i's nearest hit (None for none)."""
    d = ctx.obs.obstacle[i]
    return {"obstacle": float(d) if np.isfinite(d) else None}


def reading_per_robot(ctx: EventContext, extreme: Literal["min", "max"]) -> FloatArray:
    """The registered sensor's field an event reads (``ctx.event.field``), as (N,): itself, or
    for a field per other robot each row's least (``min``) or greatest (``max``) measured value;
    NaN where nothing was measured (the ``reading`` events)."""
    values = np.asarray(ctx.obs.sensed[ctx.event.field], dtype=float)
    if values.ndim == 1:
        return values
    measured = ~np.isnan(values)
    fill = np.inf if extreme == "min" else -np.inf
    out = (np.min if extreme == "min" else np.max)(np.where(measured, values, fill), axis=1)
    return np.where(measured.any(axis=1), out, np.nan)


def logged_reading(extreme: Literal["min", "max"]) -> Logged:
    """What a ``reading`` event logs when it fires: robot i's value of the field (None: none)."""

    def logged(ctx: EventContext, i: int) -> dict[str, Any]:
        value = float(reading_per_robot(ctx, extreme)[i])
        return {ctx.event.field: value if np.isfinite(value) else None}

    return logged


def reading_declaration(op: Literal["<", ">"]) -> dict[str, Any]:
    """What ``reading F < X`` (``op`` "<", by the field's least value over the robots measured)
    and ``reading F > X`` (">", its greatest) are declared with, but their name, test and doc."""
    word = "below" if op == "<" else "above"
    extreme: Literal["min", "max"] = "min" if op == "<" else "max"
    tail = "{value} [hysteresis {hysteresis}]"
    return {
        "syntax": (f"reading {{field}} {op} {tail}", f"reading {{field}} {word} {tail}"),
        # In the unit of the field it reads.
        "value": Arg(FIELD_DIM, "any", label="reading", doc="threshold, in the field's unit"),
        "hysteresis": Arg(FIELD_DIM, "nonnegative", label="reading hysteresis", doc="widening once true"),
        "describe": lambda ev: f"reading {ev.field} {op} {ev.value:g}",
        "logged": logged_reading(extreme),
        "scope_hint": "a registered sensor's reading: fit one with 'sensor NAME = KIND ...'",
        "noun": "reading",
    }
