"""The tables of the tick's decision as one compiled call (``fctl.fast.decide.decide_tick``).

``TickKernel.decide`` turns a tick's readings into every robot's proposed command: the
parameters of each robot's mode with their ramps, the set-point and the formation error, the
automaton's guards, the avoidance band, eq. (12)'s weights and the laws, the leaders' rows and
the numerics flags. On the Python path (the twins on) that is some forty calls a tick of a few
microseconds each, over arrays of a few numbers. Where every law and every event of a mission
is compilable, one compiled call does it all with the twins' one-robot functions, so the same
arithmetic and the same numbers (tests/fast/test_kernel_agreement.py, every shipped mission
against the numpy path, byte for byte).

This module holds what that call reads of the mission, made once (``DecisionTables.of``). The
kernel keeps the Python path for a tick where some robot switches (the compiled call stops after
the guards: the switch's records and the new mode's parameters are Python's), where the
lost-target policy scales a command, and where a leader follows a reference that is neither
constant nor a schedule (waypoints, a path). A mission with a user's law or event, a per-robot parameter or a law's own error
measure has no tables: it decides in Python, as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from fctl.controllers.compiled import OPCODES
from fctl.controllers.serial import MIN_COS_BETA, MIN_DISTANCE
from fctl.engine.laws import KeyedSetPoint
from fctl.fast.layout import PARAM_KEYS
from fctl.geometry import FloatArray
from fctl.registry.laws import SLOTS

if TYPE_CHECKING:
    from fctl.engine.kernel import TickKernel

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class DecisionTables:
    """A mission's tables for ``decide_tick``: ``statics`` are its arguments from ``ramps`` on."""

    table: Any  # the automaton's parameter table the columns index (a group's: its members')
    guarded: bool  # the automaton has edges
    unguarded: tuple[BoolArray, FloatArray, IntArray]  # latches, memories, chosen of an automaton without edges
    statics: tuple[Any, ...]  # ramps, cols, setpoint, modes, dwell, robots, reach, the guards' program, options, limits
    call: Any  # fctl.fast.decide.decide_tick

    @classmethod
    def of(cls, kernel: TickKernel, parked_after: float) -> DecisionTables | None:
        """The tables of this kernel's mission (``parked_after``: TickKernel's PARKED_AFTER);
        None where its decision needs the Python path."""
        from fctl.fast import decide  # the twins are on: the caller asked fast.ON

        runner, laws, n = kernel.runner, kernel.laws, kernel.n
        if not laws.compiled or runner.own or (runner.edges and runner.program is None):
            return None
        if not all(isinstance(source, KeyedSetPoint) for source in laws.setpoints):
            return None
        table = runner.params
        keys = list(table.keys)
        wanted = [*PARAM_KEYS, *(k for s in laws.setpoints for k in (s.d0_key, s.beta0_key))]  # type: ignore[attr-defined]
        if not set(wanted) <= set(keys):
            return None
        count = len(runner.names)
        sources = np.array([[keys.index(s.d0_key), keys.index(s.beta0_key)] for s in laws.setpoints], dtype=np.int64)  # type: ignore[attr-defined]
        # Per mode: its laws (fctl.controllers.compiled's order), then eq. (12)'s slots (SLOTS').
        modes = np.zeros((len(OPCODES) + len(SLOTS), count), dtype=np.bool_)
        for name, flags in laws.has.items():
            modes[OPCODES[name]] = flags
        for j, slot in enumerate(SLOTS):
            if slot in laws.slot_by_mode:
                modes[len(OPCODES) + j] = laws.slot_by_mode[slot]
        reach = kernel.obstacle.range
        reach = np.reshape(reach, -1) if isinstance(reach, np.ndarray) else np.asarray(reach, dtype=np.float64)
        program = runner.program
        if runner.edges:
            assert program is not None
            guards: tuple[Any, ...] = (program.codes, program.flags, program.numbers, program.edges, program.program)
            depth = program.depth
        else:
            guards = (
                np.zeros(0, dtype=np.int64), np.zeros((0, 2), dtype=np.bool_), np.zeros((0, 3)),
                np.zeros((0, 4), dtype=np.int64), np.zeros((0, 2), dtype=np.int64),
            )  # fmt: skip
            depth = 0
        statics = (
            np.array([table.start, table.end, table.duration], dtype=np.float64),
            np.array([keys.index(k) for k in PARAM_KEYS], dtype=np.int64),
            sources[laws.setpoint_choice],
            modes,
            np.asarray(runner.dwell, dtype=np.float64),
            np.array([kernel.followers, runner.has_target], dtype=np.bool_),
            np.ascontiguousarray(np.broadcast_to(reach, (n,)), dtype=np.float64),
            *guards,
            np.array([bool(runner.edges), depth, bool(kernel.sc.leader_avoids)], dtype=np.int64),
            np.array([MIN_COS_BETA, MIN_DISTANCE, parked_after], dtype=np.float64),
        )
        return cls(
            table=table,
            guarded=bool(runner.edges),
            unguarded=(np.zeros((0, n), dtype=np.bool_), np.zeros((0, n)), np.full(n, -1, dtype=np.int64)),
            statics=statics,
            call=decide.decide_tick,
        )
