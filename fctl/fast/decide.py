"""The paper's laws, eq. (12)'s blend and the singular flags as one compiled call (numba).

It reproduces ``fctl.engine.laws.LawTable.command`` bit for bit for a mode table whose laws are
all compilable (``fctl.controllers.compiled``): each robot's serial, parallel and avoidance terms
are the twins' own one-robot functions (``numba_twins.serial_one`` ...), a term counts where the
robot's mode has the law (the Python path's ``np.where(mask, term, slot)``, element by element),
and the blend is the twins' ``blend_term`` sum in the same order. A slot no law fills adds the weighted
zero, as the Python path's zero array does.
"""

from __future__ import annotations

import numpy as np

from fctl.controllers.compiled import AVOID, PARALLEL, SERIAL
from fctl.fast.compiler import jit
from fctl.fast.numba_twins import avoid_one, blend_term, parallel_one, serial_one

# live[law]: the law is off this tick, on for every robot, or on for the robots its mask says.
OFF, EVERYONE, MASKED = range(3)


@jit
def _command(live, masks, d, beta, gamma, v_target, omega_target, alpha, serial, parallel, avoid, min_cos, min_distance, w_a, w_s, w_p, aimed, v, omega, singular):  # type: ignore[no-untyped-def]
    # serial: (3, N) d0, beta0, k; parallel: (4, N) d0, beta0, k1, k2; avoid: (2, N) k1, k2.
    for i in range(d.shape[0]):
        v_a = v_s = v_p = 0.0
        o_a = o_s = o_p = 0.0
        flagged = False
        if live[SERIAL] == EVERYONE or (live[SERIAL] == MASKED and masks[SERIAL, i]):
            v_s, o_s, flagged = serial_one(d[i], beta[i], gamma[i], v_target[i], serial[0, i], serial[1, i], serial[2, i], min_cos, min_distance)
        if live[PARALLEL] == EVERYONE or (live[PARALLEL] == MASKED and masks[PARALLEL, i]):
            v_p, o_p = parallel_one(d[i], beta[i], gamma[i], v_target[i], omega_target[i], parallel[0, i], parallel[1, i], parallel[2, i], parallel[3, i])
        if live[AVOID] == EVERYONE or (live[AVOID] == MASKED and masks[AVOID, i]):
            v_a, o_a = avoid_one(alpha[i], avoid[0, i], avoid[1, i])
        v[i] = blend_term(w_a[i], v_a) + blend_term(w_s[i], v_s) + blend_term(w_p[i], v_p)
        omega[i] = blend_term(w_a[i], o_a) + blend_term(w_s[i], o_s) + blend_term(w_p[i], o_p)
        # Only serial tracking flags a singular set; it counts where its weight is positive.
        singular[i] = w_s[i] > 0.0 and flagged and aimed[i]


def command(live, masks, x, serial, parallel, avoid, min_cos, min_distance, w_a, w_s, w_p, aimed):  # type: ignore[no-untyped-def]
    """(v, omega, singular & aimed) of every robot; ``x``: the tick's ``LawInputs``."""
    n = x.d.shape[0]
    v, omega, singular = np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_)
    _command(
        live, masks, x.d, x.beta, x.gamma, x.v_target, x.omega_target, x.alpha, serial, parallel, avoid,
        min_cos, min_distance, w_a, w_s, w_p, aimed, v, omega, singular,
    )  # fmt: skip
    return v, omega, singular
