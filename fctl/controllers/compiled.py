"""The laws the compiled decide knows (``fctl.fast.decide``), by registered name.

A law registered ``compilable`` must be one of these: its term of eq. (12) is then computed, with
the blend, the singular flags and the lost-target policy's aim, in one compiled call over all
robots (``fctl.engine.laws.LawTable.compiled``), bit for bit what the law's own function and
the Python blend give. ``PARAMS`` is the order the compiled call takes each law's parameters in.
This module has no numba, so the registry can check a registration without importing it.
"""

from __future__ import annotations

SERIAL, PARALLEL, AVOID = range(3)
OPCODES = {"serial": SERIAL, "parallel": PARALLEL, "avoid": AVOID}
PARAMS = {"serial": ("d0", "beta0", "k"), "parallel": ("d0", "beta0", "k1", "k2"), "avoid": ("k1", "k2")}
