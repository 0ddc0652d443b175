"""Running the automaton on every robot at once: guards, dwell, hysteresis, Zeno watchdog.

``AutomatonRunner`` holds the per-robot discrete state (mode, time of entry, latches, timers,
the history that delays team events) and advances it one control tick at a time from an
``GuardInputs``. Everything is vectorised over robots; the Python loops run over the few
events and edges of the automaton, never over robots.

Semantics (docs/language.md):
- Guards are evaluated on the observation of the current tick; a transition that fires
  switches the mode before the controllers run, so it acts within the same tick.
- A robot leaves a mode only after its minimum dwell. Among the edges out of a mode that can
  fire, the lowest priority number wins, then the order of the file.
- Threshold guards with hysteresis stay true until the quantity passes the threshold widened by
  the hysteresis (``obstacle within r``: true at d < r, then until d >= r + h).
- Team events (scope ``leader`` or ``any``) reach robot i from robot j after
  hops(i, j) * hop_delay seconds, hops counted on the undirected formation graph (for ``any``
  each hop takes the hop delay rounded to whole control ticks).
- The Zeno watchdog reports a robot that switches more than ``zeno_max_switches`` times within
  ``zeno_window`` seconds (once per window); it does not change the switching itself.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import partial
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.automaton.compiled import GuardProgram
from fctl.automaton.model import (
    BLEND_PARAMS,
    And,
    Event,
    Guard,
    HybridAutomaton,
    Not,
    Ramp,
    Value,
    describe_guard,
    events_of,
)
from fctl.automaton.relay import LeaderRelay, TreeRelay
from fctl.registry.events import EventContext, EventType, Logged, get_event
from fctl.registry.laws import NOTHING_SENSED, all_laws, get_law, tick_field
from fctl.registry.usercode import call_user, read_only
from fctl.schema import TickFields

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]


@dataclass
class GuardInputs:
    """What each robot knows at one tick; arrays of shape (N,). Events read it.

    ``d``, ``beta``, ``gamma``: the target measurement (held while lost), for events that
    judge the target's relative state; None when the caller does not provide them.
    """

    t: float
    obstacle: FloatArray  # nearest obstacle hit from the robot's centre, inf for none
    lost: BoolArray
    position_error: FloatArray  # |measured target position - set-point| in the body frame
    waypoints_reached: int = 0  # the leader's count of reached waypoints
    waypoint_total: int = 0
    d: FloatArray | None = None
    beta: FloatArray | None = None
    gamma: FloatArray | None = None
    # The registered sensors' readings by qualified field name (``gps.x``): an event may read any.
    sensed: Mapping[str, np.ndarray] = field(default_factory=lambda: NOTHING_SENSED)
    # The whole tick's state so far (fctl.schema's fields): read it through ``field``.
    state: TickFields | None = None

    def field(self, name: str) -> np.ndarray:
        """Any field of the tick's state filled before the guards (``sensed`` fields and the
        ``position_error``) by its schema name, read-only (``fctl.registry.laws.LawInputs.field``)."""
        return tick_field(self.state, name)


def read_only_guard_inputs(obs: GuardInputs) -> GuardInputs:
    """``obs`` with every array a read-only view: what a user's event reads, so that an event
    writing into it raises instead of changing the readings the laws and trajectory.csv use
    (``fctl.registry.laws.read_only_inputs`` for laws)."""
    maybe = lambda a: None if a is None else read_only(a)  # noqa: E731
    return GuardInputs(
        t=obs.t,
        obstacle=read_only(obs.obstacle),
        lost=read_only(obs.lost),
        position_error=read_only(obs.position_error),
        waypoints_reached=obs.waypoints_reached,
        waypoint_total=obs.waypoint_total,
        d=maybe(obs.d),
        beta=maybe(obs.beta),
        gamma=maybe(obs.gamma),
        sensed=MappingProxyType({k: read_only(v) for k, v in obs.sensed.items()}) if obs.sensed else NOTHING_SENSED,
        state=obs.state,  # read through field(): read-only views
    )


@dataclass(frozen=True)
class Switch:
    """One transition of one robot, for the event log."""

    robot: int
    source: str
    target: str
    guard: str
    values: dict[str, float]


def hop_matrix(targets: tuple[int, ...]) -> NDArray[np.int64]:
    """Hop counts between all robots on the undirected formation tree."""
    n = len(targets)
    adj: list[list[int]] = [[] for _ in range(n)]
    for i, t in enumerate(targets):
        if t >= 0:
            adj[i].append(t)
            adj[t].append(i)
    hops = np.full((n, n), -1, dtype=np.int64)
    for s in range(n):
        hops[s, s] = 0
        queue = deque([s])
        while queue:
            u = queue.popleft()
            for w in adj[u]:
                if hops[s, w] < 0:
                    hops[s, w] = hops[s, u] + 1
                    queue.append(w)
    return hops


def tree_depth(targets: tuple[int, ...]) -> NDArray[np.int64]:
    """Hops from each robot up to the leader (the formation graph is a tree rooted at robot 1)."""
    # Pointer jumping: depth[i] counts the hops from i up to anc[i] (the leader's side when
    # anc[i] is -1), and each round doubles that stride, so log2(depth) rounds of O(N) instead
    # of one round per level (a platoons team's chain of heads is N / size levels deep).
    anc = np.array(targets, dtype=np.int64)
    depth = (anc >= 0).astype(np.int64)
    while (anc >= 0).any():
        up = anc >= 0
        above = np.maximum(anc, 0)
        depth = np.where(up, depth + depth[above], depth)
        anc = np.where(up, anc[above], -1)
    return depth


def _laws(automaton: HybridAutomaton) -> list[str]:
    """Every built-in law, then every other law the automaton uses, in order of first use."""
    names = [name for name, law in all_laws().items() if law.builtin]
    for mode in automaton.modes:
        for term in mode.terms:
            if term.behaviour not in names:
                get_law(term.behaviour)  # an unknown law fails here, by name
                names.append(term.behaviour)
    return names


def _param_keys(laws: list[str]) -> list[str]:
    keys = [f"{b}.{p}" for b in laws for p in get_law(b).params]
    return keys + list(BLEND_PARAMS)


@dataclass
class ParamTable:
    """Every mode's parameters as (start, end, duration) arrays: a ramp per entry."""

    keys: list[str]
    start: FloatArray  # (modes, params)
    end: FloatArray
    duration: FloatArray
    has: dict[str, BoolArray]  # law name -> (modes,) whether the mode has that term

    @classmethod
    def build(cls, automaton: HybridAutomaton) -> ParamTable:
        """Keys ``<law>.<param>`` for every built-in law and every law the automaton uses."""
        laws = _laws(automaton)
        keys = _param_keys(laws)
        m, k = len(automaton.modes), len(keys)
        start = np.zeros((m, k))
        end = np.zeros((m, k))
        dur = np.zeros((m, k))
        has = {b: np.zeros(m, dtype=bool) for b in laws}

        def put(mi: int, key: str, value: Value) -> None:
            j = keys.index(key)
            if isinstance(value, Ramp):
                start[mi, j], end[mi, j], dur[mi, j] = value.start, value.end, value.duration
            else:
                start[mi, j] = end[mi, j] = float(value)

        for mi, mode in enumerate(automaton.modes):
            for b in laws:
                for pname, default in get_law(b).defaults.items():
                    put(mi, f"{b}.{pname}", default)
            for term in mode.terms:
                has[term.behaviour][mi] = True
                for pname, value in term.params:
                    put(mi, f"{term.behaviour}.{pname}", value)
            put(mi, "alpha_s", mode.alpha_s)
            put(mi, "beta_a", mode.beta_a)
        return cls(keys=keys, start=start, end=end, duration=dur, has=has)

    def rows(self, mode: NDArray[np.int64]) -> NDArray[np.int64]:
        """The table's row of each robot's mode."""
        return mode

    def values(self, mode: NDArray[np.int64], elapsed: FloatArray) -> dict[str, FloatArray]:
        """Each parameter's value per robot, ramps evaluated at the time spent in the mode."""
        s, e, d = self.start[mode], self.end[mode], self.duration[mode]
        if (d > 0.0).any():
            with np.errstate(divide="ignore", invalid="ignore"):
                f = np.where(d > 0.0, np.clip(elapsed[:, None] / d, 0.0, 1.0), 1.0)
            v = s + (e - s) * f
        else:  # no ramp in any robot's mode: f would be all 1.0, and x * 1.0 is x, bit for bit
            v = s + (e - s)
        return {key: v[:, j] for j, key in enumerate(self.keys)}


class _Seen:
    """One tick's observation and time in mode, and their read-only views for user events
    (made on first use, once a tick for all of them: the built-in events never need them)."""

    __slots__ = ("_user", "in_mode", "obs")

    def __init__(self, obs: GuardInputs, in_mode: FloatArray) -> None:
        self.obs = obs
        self.in_mode = in_mode
        self._user: tuple[GuardInputs, FloatArray] | None = None

    def user(self) -> tuple[GuardInputs, FloatArray]:
        if self._user is None:
            self._user = (read_only_guard_inputs(self.obs), read_only(self.in_mode))
        return self._user


@dataclass
class EventState:
    """One event's registration and what it keeps from tick to tick."""

    event: Event
    kind: EventType
    latch: BoolArray  # the event's own value on the previous tick
    memory: dict[str, Any] = field(default_factory=dict)  # what the event keeps between ticks


class AutomatonRunner:
    """The discrete state of N copies of one automaton, advanced tick by tick."""

    def __init__(
        self,
        automaton: HybridAutomaton,
        targets: tuple[int, ...],
        dt: float,
        setpoints: tuple[tuple[int, str, float], ...] = (),
    ) -> None:
        self.automaton = automaton
        self.n = len(targets)
        self.dt = dt
        self.names = [m.name for m in automaton.modes]
        self.mode = np.full(self.n, automaton.index(automaton.initial), dtype=np.int64)
        self.entered = np.zeros(self.n)
        self.params = ParamTable.build(automaton)
        # parameter_values' last result, for the table it was computed from (see there).
        self._values_of: Any = None
        self._last: tuple[bytes, dict[str, FloatArray], Any] | None = None
        self.own: dict[str, tuple[NDArray[np.int64], FloatArray]] = {}
        for key in sorted({k for _, k, _ in setpoints}):
            if key not in self.params.keys:
                raise ValueError(f"unknown parameter {key!r} in a robot's set-point")
            rows = [(i, v) for i, k, v in setpoints if k == key]
            self.own[key] = (np.array([i for i, _ in rows], dtype=np.int64), np.array([v for _, v in rows]))
        self.dwell = np.array(
            [max(m.min_dwell, automaton.default_dwell) for m in automaton.modes]
        )
        self.edges = list(automaton.edges)
        self.edge_src = np.array([self.names.index(e.source) for e in self.edges], dtype=np.int64)
        self.edge_dst = np.array([self.names.index(e.target) for e in self.edges], dtype=np.int64)
        self.edge_source = self.edge_src.tolist()  # as Python ints, for step's occupied modes
        # Stable order: priority first, then position in the file.
        self.order = sorted(range(len(self.edges)), key=lambda k: (self.edges[k].priority, k))
        self.guard_texts: dict[int, str] = {}  # by edge, made when it first fires
        self._by_occupied: dict[tuple[bool, ...], list[tuple[Event, EventState]]] = {}  # _evaluated's
        self.events: dict[Event, EventState] = {}
        for edge in self.edges:
            for ev in events_of(edge.guard):
                if ev not in self.events:
                    self.events[ev] = EventState(
                        event=ev, kind=get_event(ev.kind), latch=np.zeros(self.n, dtype=bool)
                    )
        # The guards as one compiled call, where every event has a compiled twin (fctl.automaton.compiled).
        self.program = GuardProgram.build(
            list(self.events.values()), list(self.events), [e.guard for e in self.edges], self.edge_source, self.order
        )
        # Lags in ticks: to the leader for "leader" events (the depth in the tree).
        ticks_per_hop = automaton.hop_delay / dt
        self.leader_lag = np.rint(tree_depth(targets) * ticks_per_hop).astype(np.int64)
        # "any" events travel hop by hop, each hop the hop delay in whole ticks (fctl.automaton.relay).
        self.hop_ticks = int(np.rint(ticks_per_hop))
        self.targets = targets
        self.has_target = np.asarray(targets, dtype=np.int64) >= 0  # needs_target events: the rest are false
        self.max_lag = int(max(self.leader_lag.max(initial=0), self.hop_ticks * (self.n - 1)))
        self.relays: dict[Event, LeaderRelay | TreeRelay] = {}
        k = max(automaton.zeno_max_switches, 1)
        self.recent = np.full((self.n, k), -np.inf)
        self.zeno_reported = np.full(self.n, -np.inf)

    # -- events -------------------------------------------------------------------------------
    def _context(self, st: EventState, seen: _Seen) -> EventContext:
        if st.kind.builtin:
            return EventContext(event=st.event, obs=seen.obs, in_mode=seen.in_mode, latch=st.latch, memory=st.memory)
        # A user's event reads read-only views (its memory is its own to write).
        obs, in_mode = seen.user()
        return EventContext(event=st.event, obs=obs, in_mode=in_mode, latch=read_only(st.latch), memory=st.memory)

    def _own(self, st: EventState, seen: _Seen) -> BoolArray:
        """The event's value per robot on its own observation; the next tick's latch."""
        ctx = self._context(st, seen)
        if st.kind.builtin:
            value = self._per_robot(st.kind.evaluate(ctx))
        else:
            value = call_user(st.kind, "the evaluation", seen.obs.t, lambda: self._per_robot(st.kind.evaluate(ctx)), kind="event")
        if st.kind.needs_target:
            value &= self.has_target
        st.latch = value
        return value.copy()

    def _per_robot(self, out: Any) -> BoolArray:
        if isinstance(out, np.ndarray) and out.dtype == np.bool_ and out.shape == (self.n,):
            return out.copy()  # the built-in events' value: what broadcasting would copy
        return np.broadcast_to(np.asarray(out, dtype=bool), (self.n,)).copy()

    def _scoped(self, st: EventState, own: BoolArray) -> BoolArray:
        scope = st.event.scope
        # An event only the leader observes reaches the others through the formation.
        if scope == "self" and st.kind.source == "leader":
            scope = "leader"
        if scope == "self":
            return own
        if self.max_lag == 0:
            if scope == "any":
                return np.full(self.n, bool(own.any()))
            return np.full(self.n, bool(own[0]))
        relay = self.relays.get(st.event)
        if relay is None:
            relay = self.relays[st.event] = (
                TreeRelay(self.targets, self.hop_ticks) if scope == "any" else LeaderRelay(self.leader_lag)
            )
        return relay.push(own)

    def _eval(self, guard: Guard, values: dict[Event, BoolArray]) -> BoolArray:
        if isinstance(guard, Event):
            return values[guard]
        if isinstance(guard, Not):
            return ~self._eval(guard.part, values)
        parts = [self._eval(g, values) for g in guard.parts]
        out = parts[0].copy()
        for p in parts[1:]:
            out = out & p if isinstance(guard, And) else out | p
        return out

    # -- stepping -----------------------------------------------------------------------------
    def step(self, obs: GuardInputs) -> tuple[list[Switch], list[int]]:
        """Advance every robot by one tick; returns the switches made and robots flagged Zeno."""
        if not self.edges:  # one mode and no way out (no events either): nothing to evaluate
            return [], []
        if fast.ON and self.program is not None:  # every event compilable: one compiled call
            chosen, fired = self.program.choose(obs, self.mode, self.entered, self.dwell, self.has_target)
            seen = None
        else:
            seen = _Seen(obs, obs.t - self.entered)
            chosen, fired = self._choose(seen)
        if not fired:  # most ticks: no guard holds for a robot free to leave its mode
            return [], []
        return self._switch(chosen, seen if seen is not None else _Seen(obs, obs.t - self.entered))

    def switch(self, chosen: NDArray[np.int64], obs: GuardInputs) -> tuple[list[Switch], list[int]]:
        """``step``'s switches and Zeno flags for edges already chosen (``chosen``: each robot's,
        -1 for none) by the compiled step run inside a larger compiled call on ``obs``."""
        return self._switch(chosen, _Seen(obs, obs.t - self.entered))

    def _choose(self, seen: _Seen) -> tuple[NDArray[np.int64], bool]:
        """The edge each robot takes on this tick (-1: none), and whether any does: the
        reference for the compiled step (``GuardProgram.choose``)."""
        in_mode = seen.in_mode
        # The modes some robot is in: an edge out of any other is not looked at, nor a stateless
        # event only such edges read.
        occupied = np.bincount(self.mode, minlength=len(self.names)).tolist()
        values = {ev: self._scoped(st, self._own(st, seen)) for ev, st in self._evaluated(occupied)}
        free = in_mode >= self.dwell[self.mode] - 1e-9
        chosen = np.full(self.n, -1, dtype=np.int64)
        fired = False
        for k in self.order:
            if not occupied[self.edge_source[k]]:
                continue
            edge = self.edges[k]
            fire = (chosen < 0) & free & (self.mode == self.edge_src[k])
            if not fire.any():
                continue
            fire &= self._eval(edge.guard, values)
            if fire.any():
                chosen = np.where(fire, k, chosen)
                fired = True
        return chosen, fired

    def _switch(self, chosen: NDArray[np.int64], seen: _Seen) -> tuple[list[Switch], list[int]]:
        """Move the robots that chose an edge, with their records and the Zeno watchdog's."""
        obs = seen.obs
        switches: list[Switch] = []
        zeno: list[int] = []
        movers = np.flatnonzero(chosen >= 0)
        for i in movers:  # only robots that switch this tick
            k = int(chosen[i])
            edge = self.edges[k]
            switches.append(
                Switch(
                    robot=int(i),
                    source=edge.source,
                    target=edge.target,
                    guard=self._guard_text(k, obs.t),
                    values=self._guard_values(edge.guard, seen, int(i)),
                )
            )
        if len(movers):
            self.mode[movers] = self.edge_dst[chosen[movers]]
            self.entered[movers] = obs.t
            self.recent[movers] = np.roll(self.recent[movers], 1, axis=1)
            self.recent[movers, 0] = obs.t
            window = self.automaton.zeno_window
            quick = (obs.t - self.recent[movers, -1]) < window
            due = (obs.t - self.zeno_reported[movers]) >= window
            for i in movers[quick & due]:
                self.zeno_reported[i] = obs.t
                zeno.append(int(i))
        return switches, zeno

    def _evaluated(self, occupied: list[int]) -> list[tuple[Event, EventState]]:
        """The events to evaluate this tick, in order: every one but the stateless events
        (scope ``self``) that no edge out of an occupied mode reads; kept by occupied modes."""
        key = tuple(count > 0 for count in occupied)
        events = self._by_occupied.get(key)
        if events is None:
            if len(self._by_occupied) >= 1024:  # many modes, many patterns: keep the cache bounded
                self._by_occupied.clear()
            read = {ev for k, edge in enumerate(self.edges) if key[self.edge_source[k]] for ev in events_of(edge.guard)}
            events = self._by_occupied[key] = [
                (ev, st) for ev, st in self.events.items() if ev in read or not self._skippable(st)
            ]
        return events

    @staticmethod
    def _skippable(st: EventState) -> bool:
        return st.kind.stateless and st.event.scope == "self" and st.kind.source != "leader"

    def _guard_text(self, k: int, t: float) -> str:
        """Edge ``k``'s guard as events.jsonl writes it. A user's ``describe`` runs first on its
        own, so that its failure is reported as that event's."""
        text = self.guard_texts.get(k)
        if text is None:
            guard = self.edges[k].guard
            for ev in events_of(guard):
                kind = self.events[ev].kind
                if not kind.builtin:
                    call_user(kind, "the description", t, partial(kind.describe, ev), kind="event")
            text = self.guard_texts[k] = describe_guard(guard)
        return text

    def _guard_values(self, guard: Guard, seen: _Seen, i: int) -> dict[str, Any]:
        """What the events of a guard that fired saw for robot ``i``, for events.jsonl."""
        out: dict[str, Any] = {"t": seen.obs.t}
        for ev in events_of(guard):
            st = self.events[ev]
            if st.kind.logged is not None:
                out.update(self._logged(st, st.kind.logged, seen, i))
        return out

    def _logged(self, st: EventState, logged: Logged, seen: _Seen, i: int) -> Mapping[str, Any]:
        ctx = self._context(st, seen)
        if st.kind.builtin:
            return logged(ctx, i)
        return call_user(st.kind, "the logged values", seen.obs.t, lambda: dict(logged(ctx, i)), kind="event")

    def parameter_values(self, t: float) -> dict[str, FloatArray]:
        """Each parameter's value per robot at time ``t`` (read-only arrays, but for the
        parameters some robot's mode ramps now; a dict to read, not to write).

        Without a ramp the values depend on the modes alone, so they are computed again only
        on a tick after some robot switched: most ticks reuse the last ones. A ramped
        parameter is computed each tick; every other one is reused (its ramp factor would be
        1.0, and x * 1.0 is x, bit for bit)."""
        table = self.params  # a stacked group puts its own table here
        if self._values_of is not table:
            self._values_of, self._last = table, None
        last, modes = self._last, self.mode.tobytes()
        if last is None or last[0] != modes:
            last = self._last = (modes, *self._fixed_values(table))
        _, fixed, ramps = last
        if ramps is None:  # the same dict until a robot switches: its callers never write it
            return fixed
        values = dict(fixed)
        columns, s, e, d = ramps
        elapsed = t - self.entered
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(d > 0.0, np.clip(elapsed[:, None] / d, 0.0, 1.0), 1.0)
        v = s + (e - s) * f
        for j, key in enumerate(columns):
            values[key] = v[:, j]
            if key in self.own:
                rows, own = self.own[key]
                values[key][rows] = own
        return values

    def _fixed_values(self, table: Any) -> tuple[dict[str, FloatArray], tuple[list[str], FloatArray, FloatArray, FloatArray] | None]:
        """The parameters of the robots' current modes that no mode ramps (read-only), and the
        ramped ones' keys with their (start, end, duration) columns (None: no ramp)."""
        values = table.values(self.mode, np.zeros(self.n))
        for key, (rows, own) in self.own.items():
            values[key][rows] = own
        for array in values.values():
            array.flags.writeable = False  # shared by the ticks until the next switch
        row = table.rows(self.mode)
        duration = table.duration[row]
        ramped = np.flatnonzero((duration > 0.0).any(axis=0))
        if not len(ramped):
            return values, None
        columns = [table.keys[j] for j in ramped.tolist()]
        return values, (columns, table.start[row][:, ramped], table.end[row][:, ramped], duration[:, ramped])

    def mode_names(self) -> list[str]:
        return [self.names[m] for m in self.mode]
