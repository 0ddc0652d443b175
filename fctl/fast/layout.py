"""What the compiled decision (``fctl.fast.decide.decide_tick``) and its Python caller
(``fctl.engine.kernel.TickKernel``) agree on: the parameters it reads, the rows of its outputs,
the bits of its answer; and the bits of the safety check's quiet test (``quiet_check``, read by
``fctl.engine.safety``). No numba here: its callers import it whether or not the twins are on."""

from __future__ import annotations

# The parameters decide_tick reads, in the order of its ``cols`` (columns of the mode table).
PARAM_KEYS = (
    "alpha_s", "beta_a", "avoid.band", "serial.d0", "serial.beta0", "serial.k",
    "parallel.d0", "parallel.beta0", "parallel.k1", "parallel.k2", "avoid.k1", "avoid.k2",
)  # fmt: skip
A_S, B_A, BAND, S_D0, S_B0, S_K, P_D0, P_B0, P_K1, P_K2, A_K1, A_K2 = range(len(PARAM_KEYS))
SLOT_AVOID, SLOT_SERIAL, SLOT_PARALLEL = range(3)  # rows of slot_has: fctl.registry.laws.SLOTS
V, OMEGA, ERROR, D0, BETA0, SINCE = range(6)  # rows of ``out``
OUT_ROWS = 6
SINGULAR, ENGAGED, PARKED = range(3)  # rows of ``flagged``
FLAG_ROWS = 3
FIRED, NEWS, BANDED = 1, 2, 4  # bits of decide_tick's answer

# Bits of numba_twins.quiet_check's answer (0: the full check decides): quiet, and which of the
# run's closest distances (robots, obstacles) it lowered.
QUIET, QUIET_ROBOT_BELOW, QUIET_OBSTACLE_BELOW = 1, 2, 4
