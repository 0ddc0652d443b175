"""The hybrid automaton every robot runs: modes, guards, edges. Pure data, no PyBullet.

A mode is a weighted vector field of laws (eq. (12)): up to one law per slot (avoidance, serial,
parallel), each with its parameters, and the blend weights alpha_s and beta_a. Laws are looked
up by name in ``fctl.registry`` (their parameters, defaults and slots live there). Any
numeric parameter may be a ramp: it moves linearly from ``start`` to ``end`` over ``duration``
seconds after the robot enters the mode (the paper's transient nodes).

Guards are expression trees over events (``Event``, whose kinds are the registered events of
``fctl.registry.events``) combined with ``And``, ``Or``, ``Not``.
Each robot evaluates them on its own observations; an event with scope ``leader`` or ``any``
is seen through the formation graph, one ``hop_delay`` per hop.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass


@dataclass(frozen=True)
class Ramp:
    """A parameter moved linearly from ``start`` to ``end`` over ``duration`` s in its mode."""

    start: float
    end: float
    duration: float

    def at(self, elapsed: float) -> float:
        if self.duration <= 0.0:
            return self.end
        f = min(max(elapsed / self.duration, 0.0), 1.0)
        return self.start + (self.end - self.start) * f


Value = float | Ramp

BLEND_PARAMS: dict[str, float] = {"alpha_s": 0.5, "beta_a": 0.5}


@dataclass(frozen=True)
class Term:
    """One law of a mode with its parameters (every parameter the law registers present)."""

    behaviour: str
    params: tuple[tuple[str, Value], ...]

    def param(self, name: str) -> Value:
        for key, value in self.params:
            if key == name:
                return value
        raise KeyError(name)


@dataclass(frozen=True)
class Mode:
    """A node of the automaton: its behaviour terms, blend weights and switching limits."""

    name: str
    terms: tuple[Term, ...]
    alpha_s: Value = 0.5
    beta_a: Value = 0.5
    min_dwell: float = 0.0
    final: bool = False

    def term(self, behaviour: str) -> Term | None:
        for t in self.terms:
            if t.behaviour == behaviour:
                return t
        return None


@dataclass(frozen=True)
class Event:
    """An atomic condition: an instance of the registered event ``kind``.

    ``value`` and ``duration`` are SI numbers whose meaning the event defines (the registry's
    ``doc``; e.g. ``obstacle``: the distance threshold, ``clear``: the distance and how long it
    must hold). ``scope`` is "self", "leader" or "any"; ``hysteresis`` widens threshold
    events once true.
    """

    kind: str
    value: float = 0.0
    duration: float = 0.0
    scope: str = "self"
    hysteresis: float = 0.0
    field: str = ""  # the registered sensor's field it reads (``gps.x``), for events that read one


@dataclass(frozen=True)
class And:
    parts: tuple[Guard, ...]


@dataclass(frozen=True)
class Or:
    parts: tuple[Guard, ...]


@dataclass(frozen=True)
class Not:
    part: Guard


Guard = Event | And | Or | Not

def events_of(guard: Guard) -> Iterator[Event]:
    """Every atomic event in a guard, depth first."""
    if isinstance(guard, Event):
        yield guard
    elif isinstance(guard, Not):
        yield from events_of(guard.part)
    else:
        for part in guard.parts:
            yield from events_of(part)


@dataclass(frozen=True)
class Edge:
    """A transition; among edges that can fire, the lowest ``priority`` wins, then file order."""

    source: str
    target: str
    guard: Guard
    priority: int = 0
    label: str = ""


@dataclass(frozen=True)
class HybridAutomaton:
    """Modes, edges and switching safeguards; every robot runs its own copy."""

    modes: tuple[Mode, ...]
    edges: tuple[Edge, ...]
    initial: str
    hop_delay: float = 0.0
    zeno_window: float = 2.0
    zeno_max_switches: int = 6
    default_dwell: float = 0.0

    def mode(self, name: str) -> Mode:
        for m in self.modes:
            if m.name == name:
                return m
        raise KeyError(name)

    def index(self, name: str) -> int:
        return [m.name for m in self.modes].index(name)

    def edges_from(self, name: str) -> tuple[Edge, ...]:
        return tuple(e for e in self.edges if e.source == name)


def single_mode(mode: Mode) -> HybridAutomaton:
    """An automaton that only ever runs one mode (Python API convenience)."""
    return HybridAutomaton(modes=(mode,), edges=(), initial=mode.name)


def describe_guard(guard: Guard) -> str:
    """The guard as readable text (for events, summaries and graphs)."""
    if isinstance(guard, Event):
        from fctl.registry.events import get_event  # the registry sits above the model

        scope = "" if guard.scope == "self" else f"{guard.scope} "
        text = get_event(guard.kind).describe(guard)
        if guard.hysteresis:
            text += f" hysteresis {guard.hysteresis:g}"
        return scope + text
    if isinstance(guard, Not):
        return f"not ({describe_guard(guard.part)})"
    joiner = " and " if isinstance(guard, And) else " or "
    return "(" + joiner.join(describe_guard(p) for p in guard.parts) + ")"
