"""When and how a group of simulations (``fctl.engine.group``) shares one tick.

``stepper(members)`` returns the function that advances every live member by one tick and
returns the exceptions members raised, by their position in the list it was given:

- ``step_each``: each member's own tick (``fctl.engine.tick.Tick`` with M = 1), one after the
  other. The reference, and what every group whose members cannot be stacked runs.
- ``StackedGroup``: the K members' teams of N robots stacked into one team of K*N robots under
  ONE ``Tick`` over ONE ``TickKernel`` (``GroupKernel``): the sensor models, the automaton, the
  laws, the blending, saturation, the safety check and the unicycle integration run once per
  tick over K*N robots. What stays per member is what must (the ``Tick``'s part): its backend
  (a cast of exactly the rays it casts alone, its pose writes), its leader reference, its
  events, its observers and its failure. This module holds only the stacking of the members'
  state (``GroupKernel``, ``StackedRNG``, ``_StackedParams``) and the test of when it holds
  (``stackable``); the tick is ``fctl.engine.tick``'s, the same for one run and for many.

Why the stacked tick is bit-identical to each member alone: every operation over robots in the
kernel is elementwise or a reduction along a robot's own row (its rays), so a robot's numbers do
not depend on which other robots share the arrays; per-member parameters (a swept gain) become
per-robot rows of the parameter table (the table is indexed by member and mode); each random
draw is made from the member's own generator with the member's own shape and concatenated
(``StackedRNG``); whole-team decisions (``any``: skip a law no robot uses, skip saturation's
scale factors when no limit binds) only skip work whose result is an exact identity for the
robots it would not change. Which laws and events are elementwise their registration says
(``own_rows=True``: ``register_law``, ``register_event``), a user's as a built-in's: no list of
names here. ``stackable`` refuses every group where one of these arguments does not hold (a law
or event without ``own_rows``, team-wide events, waypoints, sensor faults, the neighbour list,
links and leaderless teams (their own leader row), physics dynamics, members that differ in
anything but seed, gains and start poses), and such a group runs ``step_each``.
``tests/batch/test_grouped.py`` and ``tests/engine/test_stacked.py`` compare every file.

A law or event of the stack that raises fails every member still running (the shared kernel
call cannot tell whose rows did it); stepped each, it fails only its own run.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from fctl.choices import KINEMATIC
from fctl.engine.backend import StackableBackend
from fctl.engine.kernel import Proposal, TickKernel
from fctl.engine.safety import BRUTE_FORCE_BELOW
from fctl.engine.state import TickState
from fctl.engine.tick import Tick
from fctl.registry.drives import DEFAULT_DRIVE
from fctl.results.record import OutputWriteError
from fctl.sensing.neighbour import NeighbourReading
from fctl.sensing.obstacle import ObstacleReading

if TYPE_CHECKING:
    from fctl.engine.simulation import Simulation

Step = Callable[[Sequence["Simulation"]], dict[int, BaseException]]

def stepper(members: Sequence[Simulation]) -> tuple[Step, str]:
    """The tick function for ``members`` (just reset, none finished), and which one it is:
    ``stacked``, or ``each`` with the reason the members could not be stacked."""
    if len(members) < 2:
        return step_each, "each (one run)"
    why = stackable(members)
    if why is None:
        return StackedGroup(members).step, "stacked"
    return step_each, f"each ({why})"


def step_each(members: Sequence[Simulation]) -> dict[int, BaseException]:
    """Each member's own tick, one after the other: the reference every other stepper matches."""
    failed: dict[int, BaseException] = {}
    for j, sim in enumerate(members):
        try:
            sim.advance()
        except OutputWriteError as err:  # its disk refused its rows: that run ends, not the group
            failed[j] = err
        except KeyboardInterrupt:
            raise
        except Exception as err:  # noqa: BLE001 - one member's failure is its own
            failed[j] = err
    return failed


def _structure(sc: Any) -> Any:
    """A scenario with what may differ within a stacked group blanked out."""
    auto = sc.automaton
    modes = tuple(
        dataclasses.replace(m, terms=tuple(dataclasses.replace(t, params=()) for t in m.terms), alpha_s=0.0, beta_a=0.0)
        for m in auto.modes
    )
    team = dataclasses.replace(sc.team, poses=())
    return dataclasses.replace(sc, seed=0, automaton=dataclasses.replace(auto, modes=modes), team=team, source=None)


def stackable(members: Sequence[Simulation]) -> str | None:
    """Why ``members`` cannot share one kernel, or None when they can."""
    from fctl.automaton.model import events_of
    from fctl.registry.events import get_event
    from fctl.scenario.spec import WaypointReference

    first = members[0]
    for sim in members:
        sc, k = sim.scenario, sim.kernel
        if sc.dynamics != KINEMATIC:
            return "physics dynamics"
        backend = sim.backend
        if not isinstance(backend, StackableBackend) or not backend.stackable or sim.has_own_backend:
            return "a backend of its own"
        if sim.done or sim.ticks != first.ticks or sim.tick != first.tick:
            return "members of different lengths"
        if k.neighbour_list is not None:
            return "the neighbour list"
        if sc.links is not None or sc.leaderless:
            return "links or a leaderless team"
        if k.fitted:
            return "registered sensors"
        if k.neighbour.faults.active or k.obstacle.faults.active:
            return "sensor faults"
        if isinstance(sc.reference, WaypointReference):
            return "waypoints"
        for name, law in k.laws.laws.items():
            if not law.own_rows:
                return f"the law {name!r} reads other robots' rows (own_rows=False)"
        for edge in sc.automaton.edges:
            for ev in events_of(edge.guard):
                if ev.scope != "self":
                    return f"the team-wide event '{ev.scope} {ev.kind}'"
                if not get_event(ev.kind).own_rows:
                    return f"the event {ev.kind!r} reads other robots' rows (own_rows=False)"
        if k.runner.own:
            return "per-robot or per-link values"
        if any(g.drive.name != DEFAULT_DRIVE for g in k.drives):
            return "a drive other than the differential drive"
        if any(o.reads_cast for o in sim.observers):
            return "an observer that reads the rays (reads_cast)"
        if k.n >= BRUTE_FORCE_BELOW:
            return "a team that the safety check grids"
        if not np.array_equal(k.robot_ids, first.kernel.robot_ids):
            return "different scenes"
        if sim is not first and _structure(sc) != _structure(first.scenario):
            return "different scenarios"
    return None


class StackedRNG:
    """Draws as K generators would, each its own rows: ``normal(loc, scale, (K*n, ...))`` is
    the concatenation of every member's ``normal(loc, scale, (n, ...))``."""

    def __init__(self, rngs: Sequence[np.random.Generator]) -> None:
        self.rngs = list(rngs)

    def normal(self, loc: float, scale: Any, size: tuple[int, ...]) -> np.ndarray:
        k = len(self.rngs)
        per = (size[0] // k, *size[1:])
        return np.concatenate([r.normal(loc, scale, per) for r in self.rngs])


def _cat(arrays: Sequence[np.ndarray]) -> np.ndarray:
    return np.concatenate(arrays)


class GroupKernel(TickKernel):
    """One ``TickKernel`` over K members' robots; the leader's reference per member."""

    def __init__(self, members: Sequence[Simulation], emit: Callable[[dict[str, Any]], None]) -> None:
        self.members = list(members)
        kernels = [m.kernel for m in members]
        k0 = kernels[0]
        n, count = k0.n, len(members)
        self.size = n
        sc0 = members[0].scenario
        offset = lambda t, m: t + m * n if t >= 0 else -1  # noqa: E731
        targets = tuple(offset(t, m) for m in range(count) for t in sc0.team.targets)
        poses = tuple(p for sim in members for p in sim.scenario.team.poses)
        merged = dataclasses.replace(sc0, team=dataclasses.replace(sc0.team, poses=poses, targets=targets))
        ids = np.concatenate([k.robot_ids for k in kernels])
        super().__init__(merged, ids, emit)
        self.keep_rays = False  # the members' Frames carry no cast: the rays end with the tick
        # The members' state after their own tick 0 (reset sensed and decided it), stacked.
        self.neighbour.rng = StackedRNG([k.neighbour.rng for k in kernels])  # type: ignore[assignment]
        self.obstacle.rng = StackedRNG([k.obstacle.rng for k in kernels])  # type: ignore[assignment]
        self.neighbour.reading = _stack_reading(NeighbourReading, [k.neighbour.reading for k in kernels])
        self.obstacle.reading = _stack_reading(ObstacleReading, [k.obstacle.reading for k in kernels])
        self.obstacle.restack([k.obstacle for k in kernels])
        runner, runners = self.runner, [k.runner for k in kernels]
        runner.mode = _cat([r.mode for r in runners])
        runner.entered = _cat([r.entered for r in runners])
        runner.recent = _cat([r.recent for r in runners])
        runner.zeno_reported = _cat([r.zeno_reported for r in runners])
        for ev, st in runner.events.items():
            parts = [r.events[ev] for r in runners]
            st.latch = _cat([p.latch for p in parts])
            st.memory = _stack_memory([p.memory for p in parts], n)
        # Each member's own parameter table (its gains), indexed by member and mode.
        runner.params = _StackedParams([r.params for r in runners], n)  # type: ignore[assignment]
        for name in ("v", "omega", "lost_before", "singular_before", "parked_before", "parked_since", "mode_time", "switch_count", "stopped"):
            setattr(self, name, _cat([getattr(k, name) for k in kernels]))
        self.sent = deque(
            [(_cat([k.sent[i][0] for k in kernels]), _cat([k.sent[i][1] for k in kernels])) for i in range(len(k0.sent))],
            maxlen=k0.sent.maxlen,
        )
        # A leader's row reads its own broadcast command as its "target's" (TickKernel: row 0).
        self.tgt = np.where(self.followers, self.targets, np.repeat(np.arange(count) * n, n))
        self.leaders = [k.leader for k in kernels]
        self.references = [sim.scenario.reference for sim in members]
        self.leader_rows = [m * n for m in range(count)]
        self.scenarios = count


def _stack_reading(cls: Any, readings: Sequence[Any]) -> Any:
    return cls(**{f.name: _cat([getattr(r, f.name) for r in readings]) for f in dataclasses.fields(cls)})


def _stack_memory(memories: Sequence[dict[str, Any]], n: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in memories[0].items():
        if isinstance(value, np.ndarray) and value.shape[:1] == (n,):
            out[key] = _cat([m[key] for m in memories])
        else:
            out[key] = value
    return out


class _StackedParams:
    """K members' ``ParamTable``s as one: row (member, mode) of a stacked table."""

    def __init__(self, tables: Sequence[Any], n: int) -> None:
        t0 = tables[0]
        self.keys, self.has = t0.keys, t0.has
        self.start = np.concatenate([t.start for t in tables])
        self.end = np.concatenate([t.end for t in tables])
        self.duration = np.concatenate([t.duration for t in tables])
        self.row0 = np.repeat(np.arange(len(tables)) * len(t0.start), n)

    def rows(self, mode: np.ndarray) -> np.ndarray:
        """Each stacked robot's row: its member's table, its mode."""
        return self.row0 + mode

    def values(self, mode: np.ndarray, elapsed: np.ndarray) -> dict[str, np.ndarray]:
        # ParamTable.values on this member's rows: the same arithmetic, row by row.
        row = self.row0 + mode
        s, e, d = self.start[row], self.end[row], self.duration[row]
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(d > 0.0, np.clip(elapsed[:, None] / d, 0.0, 1.0), 1.0)
        v = s + (e - s) * f
        return {key: v[:, j] for j, key in enumerate(self.keys)}


class StackedGroup:
    """A group's members stacked into one kernel and stepped by one ``Tick``."""

    def __init__(self, members: Sequence[Simulation]) -> None:
        self.members = list(members)
        self.index = {id(sim): m for m, sim in enumerate(members)}
        self.n = members[0].n
        kernel = GroupKernel(members, self._emit)
        poses = _cat([sim.poses for sim in members])
        self.tick = Tick(members, kernel, poses, k=members[0].tick, proposal=_stack_proposal([sim.proposal for sim in members], kernel.targets))
        self.tick.share_writers()
        # From here the stack senses and records for the members: a member closed early (an
        # interrupt) ends at the last tick the stack recorded, not at its own stale tick 0.
        for sim in members:
            sim.adopt()

    def _emit(self, record: dict[str, Any]) -> None:
        # A merged robot number (1..K*N) back to its member and its own number.
        m, local = divmod(int(record["robot"]) - 1, self.n)
        if m in self.tick.dead:
            return
        record["robot"] = local + 1
        if record.get("kind") in ("target_lost", "target_found"):
            record["target"] = int(record["target"]) - m * self.n
        member = self.members[m].kernel
        if record.get("kind") == "target_lost":
            # The member's count of targets lost: one event per loss, as TickKernel.sense counts.
            member.lost_count += 1
        member.emit(record)

    def step(self, live: Sequence[Simulation]) -> dict[int, BaseException]:
        failed = self.tick.step()
        return {j: failed[self.index[id(sim)]] for j, sim in enumerate(live) if self.index[id(sim)] in failed}


def _stack_proposal(proposals: Sequence[Proposal], targets: np.ndarray) -> Proposal:
    return Proposal(
        v=_cat([p.v for p in proposals]),
        omega=_cat([p.omega for p in proposals]),
        d0=_cat([p.d0 for p in proposals]),
        beta0=_cat([p.beta0 for p in proposals]),
        mode=_cat([p.mode for p in proposals]),
        law_inputs=proposals[0].inputs,
        state=_stack_state([p.state for p in proposals if p.state is not None], targets),
    )


def _stack_state(states: Sequence[TickState], targets: np.ndarray) -> TickState | None:
    """The members' states of one tick as one: each field's rows, member after member."""
    if not states:
        return None
    s0 = states[0]
    names = [name for name in s0.values if all(name in s.values for s in states)]
    values = {name: _cat([s.values[name] for s in states]) for name in names}
    return TickState(s0.t, s0.k, _cat([s.poses for s in states]), targets, values, scenarios=len(states))
