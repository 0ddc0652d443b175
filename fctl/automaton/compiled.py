"""An automaton's guards as a program for the compiled step (``fctl.fast.guards``).

When every event of an automaton is registered ``compilable`` and read on the robot's own
observation (scope ``self``), one compiled call does what ``AutomatonRunner.step`` does in
Python before anyone switches: it evaluates the events, tests the dwell and picks, for every
robot, the first edge out of its mode whose guard holds. The rest of a step (the switch
records, the Zeno watchdog) stays in Python and runs only on ticks where someone switches.

A guard becomes postfix code over the automaton's events: ``(EV, e)`` pushes event e's value,
``(NOT, 0)`` negates the top, ``(AND, k)`` and ``(OR, k)`` fold the top k. The events' latches
and memories live in two (events, robots) arrays that the runner's event states view row by
row, so the Python path, the records of a switch and a group's stacking read the same values.
This module does not import numba.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from fctl.automaton.model import And, Event, Guard, Not, Or

if TYPE_CHECKING:
    from fctl.automaton.step import EventState, GuardInputs

# The events the compiled step knows, by registered kind: a kind registered compilable must be one.
TIME, IN_MODE, LOST, FOUND, OBSTACLE, CLEAR, CONVERGED = range(7)
OPCODES = {"time": TIME, "in_mode": IN_MODE, "lost": LOST, "found": FOUND, "obstacle": OBSTACLE, "clear": CLEAR, "converged": CONVERGED}
EV, NOT, AND, OR = range(4)  # the instructions of a guard
STATELESS, NEEDS_TARGET = range(2)  # the columns of an event's flags
MEMORY = "last_near"  # the memory a ``clear`` event keeps (fctl.events.clear)


@dataclass
class GuardProgram:
    """The compiled step's tables for one automaton; ``choose`` runs it on a tick."""

    states: list[EventState]  # the events, in the runner's order
    codes: NDArray[np.int64]  # (E,) each event's opcode
    flags: NDArray[np.bool_]  # (E, 2) stateless, needs a target
    numbers: NDArray[np.float64]  # (E, 3) value, duration, hysteresis
    edges: NDArray[np.int64]  # (K, 4) edge, source, first instruction, last + 1: in evaluation order
    program: NDArray[np.int64]  # (P, 2) instruction, argument
    depth: int  # the deepest stack a guard needs
    _latch: NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0), dtype=np.bool_))  # (E, N), viewed by the states' latches
    _memory: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))  # (E, N), viewed by the clear events' memories
    _rows: list[tuple[EventState, Any, Any]] = field(default_factory=list)  # each state, its latch and memory views
    _chosen: NDArray[np.int64] = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    _kernel: Any = None  # fctl.fast.guards.choose, once imported

    @classmethod
    def build(cls, states: Sequence[EventState], events: Sequence[Event], guards: Sequence[Guard], sources: Sequence[int], order: Sequence[int]) -> GuardProgram | None:
        """The program of an automaton, or None where an event is not compilable (a user's, a
        relayed one, one only the leader observes): such an automaton steps in Python."""
        for st in states:
            if not (st.kind.compilable and st.event.scope == "self" and st.kind.source == "robot"):
                return None
        index = {ev: e for e, ev in enumerate(events)}
        rows: list[tuple[int, int, int, int]] = []
        program: list[tuple[int, int]] = []
        depth = 0
        for k in order:
            start = len(program)
            depth = max(depth, _emit(guards[k], index, program))
            rows.append((k, sources[k], start, len(program)))
        return cls(
            states=list(states),
            codes=np.array([OPCODES[st.kind.name] for st in states], dtype=np.int64),
            flags=np.array([(st.kind.stateless, st.kind.needs_target) for st in states], dtype=np.bool_).reshape(-1, 2),
            numbers=np.array([(st.event.value, st.event.duration, st.event.hysteresis) for st in states], dtype=np.float64).reshape(-1, 3),
            edges=np.array(rows, dtype=np.int64).reshape(-1, 4),
            program=np.array(program, dtype=np.int64).reshape(-1, 2),
            depth=depth,
        )

    def choose(self, obs: GuardInputs, mode: NDArray[np.int64], entered: NDArray[np.float64], dwell: NDArray[np.float64], has_target: NDArray[np.bool_]) -> tuple[NDArray[np.int64], bool]:
        """The edge each robot takes on this tick (-1: none; the array is reused on the next
        tick), and whether any does; the events' latches and memories advance as on the Python
        path."""
        kernel = self._kernel
        if kernel is None:
            from fctl.fast import guards  # numba: only once the twins are in use

            kernel = self._kernel = guards.choose
        latch, memory, chosen = self.buffers(len(mode))
        fired = kernel(
            obs.t, mode, entered, dwell, has_target, obs.obstacle, obs.lost, obs.position_error,
            self.codes, self.flags, self.numbers, self.edges, self.program, self.depth, latch, memory, chosen,
        )  # fmt: skip
        return chosen, bool(fired)

    def buffers(self, n: int) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.int64]]:
        """The events' (E, N) latches and memories, and the (N,) array a step writes each
        robot's chosen edge into (reused from tick to tick): what ``choose`` passes the
        compiled step, for a caller that runs that step inside a larger compiled call
        (``fctl.engine.decision``)."""
        latch, memory = self._bound()
        if len(self._chosen) != n:
            self._chosen = np.empty(n, dtype=np.int64)
        return latch, memory, self._chosen

    def _bound(self) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
        """The (E, N) latches and memories, made again from the event states whenever one of
        them no longer views its row (the first tick, after the Python path ran, a group's
        stacking)."""
        for st, row, kept in self._rows:
            if st.latch is not row or (kept is not None and st.memory.get(MEMORY) is not kept):
                break
        else:
            if self._rows:
                return self._latch, self._memory
        n = len(self.states[0].latch)
        latch = self._latch = np.zeros((len(self.states), n), dtype=np.bool_)
        memory = self._memory = np.full((len(self.states), n), -np.inf)
        self._rows = []
        for e, st in enumerate(self.states):
            latch[e] = st.latch
            st.latch = latch[e]
            if self.codes[e] == CLEAR:
                memory[e] = st.memory.get(MEMORY, memory[e])
                st.memory[MEMORY] = memory[e]
            self._rows.append((st, st.latch, st.memory.get(MEMORY) if self.codes[e] == CLEAR else None))
        return latch, memory


def _emit(guard: Guard, index: dict[Event, int], program: list[tuple[int, int]]) -> int:
    """Append ``guard``'s postfix code; the stack depth it needs."""
    if isinstance(guard, Event):
        program.append((EV, index[guard]))
        return 1
    if isinstance(guard, Not):
        depth = _emit(guard.part, index, program)
        program.append((NOT, 0))
        return depth
    assert isinstance(guard, (And, Or))
    depth = 0
    for j, part in enumerate(guard.parts):
        depth = max(depth, j + _emit(part, index, program))
    program.append((AND if isinstance(guard, And) else OR, len(guard.parts)))
    return depth
