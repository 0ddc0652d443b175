"""The automaton's guards and transitions as one compiled call (numba): a tick's events, the
dwell test and the first edge that fires for every robot.

It reproduces ``fctl.automaton.step.AutomatonRunner``'s Python path bit for bit: an event's
value is a comparison of the same doubles (a threshold is widened by the same addition, ``t -
entered`` is the same subtraction), so only which robots compare true could differ, and they
do not. The program it runs is built by ``fctl.automaton.compiled`` (numba-free); the codes
below are that module's.
"""

from __future__ import annotations

import numpy as np

from fctl.automaton.compiled import (
    AND,
    CLEAR,
    CONVERGED,
    EV,
    FOUND,
    IN_MODE,
    LOST,
    NEEDS_TARGET,
    NOT,
    OBSTACLE,
    STATELESS,
    TIME,
)
from fctl.fast.compiler import jit

EPS_TIME = 1e-9  # the events' and the dwell's allowance for a clock summed tick by tick


@jit
def _stateful(t, obstacle, error, has_target, codes, flags, numbers, latch, memory):  # type: ignore[no-untyped-def]
    # Every event that keeps a latch or a memory, for every robot: what the Python path
    # evaluates on every tick whatever modes are occupied.
    for e in range(codes.shape[0]):
        if flags[e, STATELESS]:
            continue
        code = codes[e]
        value, duration, wide = numbers[e, 0], numbers[e, 1], numbers[e, 0] + numbers[e, 2]
        for i in range(latch.shape[1]):
            if code == OBSTACLE:
                now = obstacle[i] < (wide if latch[e, i] else value)
            elif code == CONVERGED:
                now = error[i] < (wide if latch[e, i] else value)
            elif code == CLEAR:  # the clock restarts on every tick something is near
                if obstacle[i] < (value if latch[e, i] else wide):
                    memory[e, i] = t
                now = (t - memory[e, i]) >= duration - EPS_TIME
            else:  # no other event keeps a state (fctl.automaton.compiled.OPCODES)
                now = False
            if flags[e, NEEDS_TARGET]:
                now = now and has_target[i]
            latch[e, i] = now


@jit
def _value(e, i, t, entered, lost, has_target, codes, flags, numbers, latch):  # type: ignore[no-untyped-def]
    if not flags[e, STATELESS]:
        return latch[e, i]  # this tick's, from _stateful
    code = codes[e]
    if code == TIME:
        now = t >= numbers[e, 0] - EPS_TIME
    elif code == IN_MODE:
        now = (t - entered[i]) >= numbers[e, 0] - EPS_TIME
    elif code == LOST:
        now = lost[i]
    elif code == FOUND:
        now = not lost[i]
    else:  # no other event is stateless (fctl.automaton.compiled.OPCODES)
        now = False
    if flags[e, NEEDS_TARGET]:
        now = now and has_target[i]
    return now


@jit
def choose(t, mode, entered, dwell, has_target, obstacle, lost, error, codes, flags, numbers, edges, program, depth, latch, memory, chosen):  # type: ignore[no-untyped-def]
    """Write into ``chosen`` the edge each robot takes this tick (-1: none); True when some
    robot takes one. ``edges`` rows, in evaluation order: (edge, source mode, first and last
    + 1 instruction of its guard in ``program``)."""
    _stateful(t, obstacle, error, has_target, codes, flags, numbers, latch, memory)
    stack = np.empty(max(depth, 1), dtype=np.bool_)
    fired = False
    for i in range(mode.shape[0]):
        chosen[i] = -1
        if not ((t - entered[i]) >= dwell[mode[i]] - EPS_TIME):
            continue
        for r in range(edges.shape[0]):
            if edges[r, 1] != mode[i]:
                continue
            top = 0
            for p in range(edges[r, 2], edges[r, 3]):
                op, arg = program[p, 0], program[p, 1]
                if op == EV:
                    stack[top] = _value(arg, i, t, entered, lost, has_target, codes, flags, numbers, latch)
                    top += 1
                elif op == NOT:
                    stack[top - 1] = not stack[top - 1]
                else:
                    out = op == AND
                    for j in range(top - arg, top):
                        out = (out and stack[j]) if op == AND else (out or stack[j])
                    top -= arg
                    stack[top] = out
                    top += 1
            if stack[0]:
                chosen[i] = edges[r, 0]
                fired = True
                break
    return fired

