"""The hybrid automaton every robot runs: modes, guards, edges. Pure data, no PyBullet.

A mode is a weighted vector field of behaviours (eq. (12)): up to one avoidance, one serial and
one parallel term, each with its parameters, and the blend weights alpha_s and beta_a. Any
numeric parameter may be a ramp: it moves linearly from ``start`` to ``end`` over ``duration``
seconds after the robot enters the mode (the paper's transient nodes).

Guards are expression trees over events (``Event``) combined with ``And``, ``Or``, ``Not``.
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

BEHAVIOURS = ("serial", "parallel", "parallel10", "avoid")

# Parameters of each behaviour with their defaults (SI units, radians). These defaults are the
# paper's own choices where it gives them (k1 = k2 = 1 in eq. (8); c = (1, 0.5, 1, 1, 1) as in
# ../shared/paper/NOTES.md); the rest are values a lab robot of 0.2 m tolerates.
BEHAVIOUR_PARAMS: dict[str, dict[str, float]] = {
    "serial": {"d0": 0.8, "beta0": 0.0, "k": 0.5},
    "parallel": {"d0": 0.8, "beta0": 1.5707963267948966, "k1": 1.0, "k2": 1.0},
    "parallel10": {
        "d0": 0.8,
        "beta0": 1.5707963267948966,
        "c1": 1.0,
        "c2": 0.5,
        "c3": 1.0,
        "c4": 1.0,
        "c5": 1.0,
    },
    "avoid": {"k1": 0.1, "k2": 0.5},
}

BLEND_PARAMS: dict[str, float] = {"alpha_s": 0.5, "beta_a": 0.5}


@dataclass(frozen=True)
class Term:
    """One behaviour of a mode with its parameters (every key of BEHAVIOUR_PARAMS present)."""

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
    """An atomic condition.

    kinds and their ``value``:
      obstacle   value = distance threshold (m): the nearest obstacle ray hit is closer
      clear      value = distance (m), ``duration`` = how long no hit closer than it
      time       value = mission time (s) reached
      in_mode    value = time spent in the current mode (s)
      converged  value = formation position error tolerance (m)
      lost       the target is not measured (out of range, FOV, occluded)
      found      the target is measured
      waypoint   value = index of the leader's waypoint reached (-1: the last)
    ``scope`` is "self", "leader" or "any"; ``hysteresis`` widens threshold guards once true.
    """

    kind: str
    value: float = 0.0
    duration: float = 0.0
    scope: str = "self"
    hysteresis: float = 0.0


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

EVENT_KINDS = ("obstacle", "clear", "time", "in_mode", "converged", "lost", "found", "waypoint")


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
        scope = "" if guard.scope == "self" else f"{guard.scope} "
        k = guard.kind
        if k == "obstacle":
            text = f"obstacle within {guard.value:g}"
        elif k == "clear":
            text = f"clear of {guard.value:g} for {guard.duration:g}s"
        elif k == "time":
            text = f"time >= {guard.value:g}s"
        elif k == "in_mode":
            text = f"in mode for {guard.value:g}s"
        elif k == "converged":
            text = f"converged within {guard.value:g}"
        elif k in ("lost", "found"):
            text = f"target {k}"
        elif k == "waypoint":
            # Waypoints are numbered from 1 in the language, stored from 0; -1 is the last.
            text = "waypoint last reached" if guard.value < 0 else f"waypoint {int(guard.value) + 1} reached"
        else:
            text = k
        if guard.hysteresis:
            text += f" hysteresis {guard.hysteresis:g}"
        return scope + text
    if isinstance(guard, Not):
        return f"not ({describe_guard(guard.part)})"
    joiner = " and " if isinstance(guard, And) else " or "
    return "(" + joiner.join(describe_guard(p) for p in guard.parts) + ")"
