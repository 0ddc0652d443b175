"""One tick of M runs of a mission: M = 1 for a ``Simulation``, M > 1 for a stacked group.

    tick = Tick(members, kernel, poses)   # kernel: the run's own (M = 1) or a GroupKernel
    tick.sense_and_decide()               # the first tick, after the world is built
    failed = tick.step(override)          # record, advance, sense and decide; who failed

A tick records the tick about to be commanded (the safety check first, so that a robot found
in contact is stopped from this tick; then the commands saturated and broadcast, the mode
times, the logs and the observers), advances the world one control period, and senses and
decides the next tick. The M runs' robots are the rows of one set of arrays (run m's rows
m*N..(m+1)*N), and the kernel, the safety check (``safety.check_members``) and the trajectory
rows run once over all of them. What stays per run is what must: its backend (a ray cast of
exactly its own rays, its pose writes), its events, its observers, its files and its failure:
an exception in run m's own part (its disk, its observer) ends run m and no other.

For M = 1 the kernel is the run's own and the backend is called directly: the same calls, in
the same order, as the run has always made, and an exception ends the run at once.
``fctl.engine.stacked`` builds the kernel of M > 1 runs and says when runs may share one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from fctl.engine.backend import RayHits, StackableBackend
from fctl.engine.kernel import Proposal, RayRequest, TickKernel, UserCodeError
from fctl.engine.observation import Observation, observation_of
from fctl.engine.observers import Frame, Observer, RunDirectoryWriter
from fctl.engine.safety import check_members
from fctl.engine.state import TickState, log_columns
from fctl.geometry import FloatArray
from fctl.registry.laws import NeighbourList
from fctl.results.csv_rows import TickRows
from fctl.results.record import AFTER_MODE, BEFORE_MODE, OutputWriteError

if TYPE_CHECKING:
    from fctl.engine.simulation import Simulation


class Tick:
    """The tick of ``members`` over ``kernel``; see the module docstring."""

    def __init__(
        self,
        members: Sequence[Simulation],
        kernel: TickKernel,
        poses: FloatArray,
        *,
        k: int = 0,
        proposal: Proposal | None = None,
    ) -> None:
        first = members[0]
        self.members = list(members)
        self.single = len(members) == 1
        self.n = first.n
        self.kernel = kernel
        self.poses = poses
        self.k = k
        self.dt = 1.0 / first.scenario.timing.control_rate
        self.ticks = int(round(first.scenario.duration / self.dt))
        self.proposal: Proposal = proposal  # type: ignore[assignment]  # decided before the first record
        self.sensed = False  # a tick sensed and decided since the last record
        self.recorded = k  # the last tick recorded (the summary's ticks)
        self.dead: set[int] = set()
        self.failed: dict[int, BaseException] = {}
        self._rows: dict[tuple[int, int], list[np.ndarray]] = {}
        self._writers: list[RunDirectoryWriter] | None = None
        self._tick_rows: TickRows | None = None  # the writers' rows (_log)
        self._observers: list[Observer] = []  # a run alone's (observe); a group's: _others
        self._stack_backends: list[StackableBackend] | None = None
        self._others: list[list[Observer]] = []  # each member's observers the group calls itself (_watch)
        self._watched: list[int] = []  # the members with any
        if not self.single:
            self._watch([list(sim.observers) for sim in members])
        self._live: tuple[int, list[Tick]] | None = None  # _live_ticks' list, for how many had ended
        self._checked: list[TickKernel] | None = None  # the runs the safety check watches

    def observe(self, observers: Sequence[Observer]) -> None:
        """The observers of a run alone (M = 1), once they have started."""
        self._observers = list(observers)
        self.kernel.keep_rays = any(o.reads_cast for o in self._observers)

    def share_writers(self) -> None:
        """Write every member's trajectory.csv in one formatting pass over all robots (``_log``)
        when each member has a run directory of the same logging (as in a batch); every other
        observer sees each member's Frame."""
        found = [[o for o in sim.observers if isinstance(o, RunDirectoryWriter)] for sim in self.members]
        if all(len(f) == 1 and f[0].csv_writer is not None for f in found):
            writers = [f[0] for f in found]
            if len({(w.every_log, w.obstacle_range) for w in writers}) == 1:
                self._writers = writers
        self._watch([
            [o for o in sim.observers if self._writers is None or not isinstance(o, RunDirectoryWriter)] for sim in self.members
        ])

    def _watch(self, others: list[list[Observer]]) -> None:
        self._others = others
        self._watched = [m for m, own in enumerate(others) if own]

    # -- the tick ---------------------------------------------------------------------------
    def step(self, override: FloatArray | None = None) -> dict[int, BaseException]:
        """Command the current tick (``override``: (M*N, 2|3), NaN where the automaton
        decides), advance, sense and decide the next; the members that failed, by position."""
        self.failed = {}
        if self.single:
            self._step(override)
            return {}
        try:
            self._step(override)
        except UserCodeError as err:
            # A law or event shared by the stack raised (one that promised own_rows): the
            # kernel cannot say whose rows did it, so every member still running ends with it.
            self.sync()
            for m in range(len(self.members)):
                if m not in self.dead:
                    self.dead.add(m)
                    self.failed[m] = err
        return self.failed

    def _step(self, override: FloatArray | None) -> None:
        self.record(False, override)
        self._advance()
        self.k += 1
        self.sense_and_decide()
        if self.k == self.ticks:
            self.record(True)
            self.finish()

    def finish(self) -> None:
        """The last tick is recorded: every member writes its summary."""
        if self.single:
            self.members[0].finish(True)
            return
        self.sync()
        for m, sim in enumerate(self.members):
            self.call(m, sim.finish, True)

    def sense_and_decide(self) -> None:
        k, t = self.k, self.k * self.dt
        kernel = self.kernel
        request = kernel.ray_request(k, self.poses)
        hits = None
        if request is not None and len(request.starts):
            hits = self._cast(request)
        kernel.sense(t, self.poses, request, hits)
        self.proposal = kernel.decide(t, self.poses)
        self.sensed = True
        if not self.single:
            for own in self._live_ticks():  # each member's adopt(tick=k), without a call a member
                own.k, own.sensed = k, False

    def record(self, last: bool, override: FloatArray | None = None) -> None:
        """Record the current tick: the safety check, the commands, the mode times, the logs."""
        self.sensed = False
        k, t = self.k, self.k * self.dt
        kernel, p = self.kernel, self.proposal
        if k % kernel.every_check == 0 or last:
            if self._checked is None:  # one list for the group's life: the safety stack keys on it
                self._checked = [kernel] if self.single else [sim.kernel for sim in self.members]
            stopped = check_members(self._checked, t, self.poses[:, :2], self.call, self.dead)
            if not self.single and stopped is not None:
                kernel.stopped = stopped
        kernel.actuate(p, override)  # fills the state's applied commands
        kernel.count_mode_time(p.mode, last)
        self.recorded = k
        if self.single:
            if self._observers:  # else a bare loop (benchmarks, the envs without recording)
                frame = Frame(k=k, t=t, last=last, state=self._state(p), cast=kernel.last_cast)
                for o in self._observers:
                    o.tick(frame)
            return
        self._record_members(k, t, last)

    def _record_members(self, k: int, t: float, last: bool) -> None:
        state = self._state(self.proposal)
        writers = self._writers
        if writers is not None and (k % writers[0].every_log == 0 or last):
            self._log(state)
        for own in self._live_ticks():  # each member's adopt(recorded=k)
            own.recorded, own.sensed = k, False
        frozen = None
        for m in self._watched:
            if m in self.dead:
                continue
            others = [o for o in self._others[m] if o.reads_ticks]
            if not others:
                continue
            sim = self.members[m]
            if frozen is None:  # one copy of every array (truth included) for all members' observers
                frozen = state.freeze()
            frame = Frame(k=k, t=t, last=last, state=frozen.member(m, sim.kernel.targets), cast=None)
            self.call(m, _tick_observers, others, frame)

    def _live_ticks(self) -> list[Tick]:
        """The own ``Tick`` of every member still running, in member order (made again when
        one has ended)."""
        if self._live is None or self._live[0] != len(self.dead):
            self._live = (len(self.dead), [sim.own_tick for m, sim in enumerate(self.members) if m not in self.dead])
        return self._live[1]

    def _backends(self) -> list[StackableBackend]:
        """The members' backends, in member order (fixed while the group lives)."""
        if self._stack_backends is None:
            self._stack_backends = [sim.backend for sim in self.members]  # type: ignore[misc]
        return self._stack_backends

    def _state(self, p: Proposal) -> TickState:
        state = p.state
        assert state is not None  # the kernel's decide made it
        return state

    def _advance(self) -> None:
        kernel = self.kernel
        if self.single:
            backend = self.members[0].backend
            assert backend is not None  # set while started and not finished
            lateral = (kernel.vy,) if kernel.holonomic else ()  # only a holonomic drive moves sideways
            self.poses = backend.advance(kernel.v, kernel.omega, *lateral)
            return
        # The unicycle over every robot at once, poses written through each member's client.
        backends = self._backends()
        self.poses = backends[0].advance_stack(backends, self.poses, kernel.v, kernel.omega, self.dt, self.dead, self.call)

    def _cast(self, request: RayRequest) -> RayHits:
        """Each member casts exactly the batch it casts alone: its obstacle rays, then its
        sight lines; the hits go back to the stacked layout."""
        if self.single:
            backend = self.members[0].backend
            assert backend is not None
            return backend.cast(request.starts, request.ends)
        count = len(self.members)
        m_ob, m_t = request.obstacle, request.target
        ob_per, t_per = m_ob // count, m_t // count
        key = (m_ob, m_t)
        if key not in self._rows:
            self._rows[key] = [
                np.r_[m * ob_per : (m + 1) * ob_per, m_ob + m * t_per : m_ob + (m + 1) * t_per] for m in range(count)
            ]
        backends = self._backends()
        return backends[0].cast_stack(backends, request.starts, request.ends, self._rows[key], self.dead, self.call)

    def _log(self, state: TickState) -> None:
        """``RunDirectoryWriter.tick`` then ``RunWriter.rows`` of every member at once: the
        columns over all robots formatted in one ``TickRows`` call, each member's rows to its
        own trajectory.csv (one write per tick, as alone)."""
        writers = self._writers
        assert writers is not None
        cols = log_columns(state, self.kernel.followers, writers[0].obstacle_range)
        if self._tick_rows is None:
            w0 = writers[0].csv_writer
            self._tick_rows = TickRows(w0.head_texts, w0.modes, BEFORE_MODE, AFTER_MODE, runs=len(self.members))
        texts = self._tick_rows.format(float(state.t), cols, state["mode"])
        for m, w in enumerate(writers):
            if m not in self.dead and w.csv_writer is not None:
                self.call(m, w.csv_writer.trajectory.write, texts[m])

    def close(self) -> None:
        """End every member still running at the current tick, ``complete: false``, recording
        that tick as its last (sensed, never commanded), as a run closed early alone does."""
        if self.sensed:
            self.record(True)
        if not self.single:
            self.sync()
        for m, sim in enumerate(self.members):
            self.call(m, sim.finish, False)

    def observation(self, m: int | None = 0) -> Observation:
        """Member ``m``'s readings of the tick about to be commanded (``None``: every member's
        rows as one team's, in order), as the caller's own copies (writing into one changes
        neither the run nor another observation)."""
        kernel = self.kernel
        whole = self._state(self.proposal)
        state = whole if self.single or m is None else whole.member(m, self.members[m].kernel.targets)
        return observation_of(
            state,
            angles=kernel.obstacle.angles,
            mode_names=tuple(kernel.runner.names),
            lateral=kernel.holonomic,
            neighbours=_copied(kernel.neighbours) if self.single else None,  # a group has no list
        )

    # -- members ----------------------------------------------------------------------------
    def rows(self, m: int) -> slice:
        """Member ``m``'s rows of the tick's arrays."""
        return slice(m * self.n, (m + 1) * self.n)

    def call(self, m: int, fn: Callable[..., object], *args: object) -> None:
        """``fn(*args)`` for member ``m``: alone, at once; in a group an exception ends that
        member only (and a member already ended is left alone)."""
        if self.single:
            fn(*args)
            return
        if m in self.dead:
            return
        try:
            fn(*args)
        except OutputWriteError as err:  # its disk refused its rows: that run ends, not the group
            self.dead.add(m)
            self.failed[m] = err
        except KeyboardInterrupt:
            raise
        except Exception as err:  # noqa: BLE001 - one member's failure is its own
            self.dead.add(m)
            self.failed[m] = err

    def sync(self) -> None:
        """Write the tick's state back into each member (M > 1) for its summary."""
        kernel, p = self.kernel, self.proposal
        for m, sim in enumerate(self.members):
            if m in self.dead:
                continue
            sl = self.rows(m)
            mk = sim.kernel
            mk.mode_time = kernel.mode_time[sl]
            mk.switch_count = kernel.switch_count[sl]
            mk.stopped = kernel.stopped[sl]
            mk.v, mk.omega = kernel.v[sl], kernel.omega[sl]
            proposal = Proposal(
                v=p.v[sl], omega=p.omega[sl], d0=p.d0[sl], beta0=p.beta0[sl], mode=p.mode[sl], law_inputs=p.inputs,
                state=p.state.member(m, mk.targets) if p.state is not None else None,
            )  # fmt: skip
            sim.adopt(poses=self.poses[sl], proposal=proposal)


def _copied(neighbours: NeighbourList | None) -> NeighbourList | None:
    if neighbours is None:
        return None
    return NeighbourList(**{f.name: np.array(getattr(neighbours, f.name)) for f in dataclasses.fields(neighbours)})


def _tick_observers(observers: Sequence[Observer], frame: Frame) -> None:
    for o in observers:
        o.tick(frame)
