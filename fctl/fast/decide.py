"""The paper's laws, eq. (12)'s blend and the singular flags as one compiled call (numba).

It reproduces ``fctl.engine.laws.LawTable.command`` bit for bit for a mode table whose laws are
all compilable (``fctl.controllers.compiled``): each robot's serial, parallel and avoidance terms
are the twins' own one-robot functions (``numba_twins.serial_one`` ...), a term counts where the
robot's mode has the law (the Python path's ``np.where(mask, term, slot)``, element by element),
and the blend is the twins' ``blend_term`` sum in the same order. A slot no law fills adds the weighted
zero, as the Python path's zero array does.

``decide_tick`` goes further: a tick's whole decision in one call (``fctl.engine.decision``),
from the readings to the proposed commands, the automaton's parameters, guards
(``guards.choose``) and the numerics flags included, with the same one-robot functions.
"""

from __future__ import annotations

import numpy as np

from fctl.controllers.compiled import AVOID, PARALLEL, SERIAL
from fctl.fast.compiler import jit
from fctl.fast.guards import choose
from fctl.fast.layout import (
    A_K1,
    A_K2,
    A_S,
    B_A,
    BAND,
    BANDED,
    BETA0,
    D0,
    ENGAGED,
    ERROR,
    FIRED,
    NEWS,
    OMEGA,
    OUT_ROWS,
    P_B0,
    P_D0,
    P_K1,
    P_K2,
    PARKED,
    S_B0,
    S_D0,
    S_K,
    SINCE,
    SINGULAR,
    SLOT_AVOID,
    SLOT_PARALLEL,
    SLOT_SERIAL,
    V,
)  # fmt: skip
from fctl.fast.numba_twins import (
    avoid_one,
    blend_term,
    error_one,
    parallel_one,
    serial_one,
    weights_one,
)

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


# -- the whole decision of a tick (fctl.engine.decision) ---------------------------------------
@jit
def _ramped(s, e, duration, elapsed):  # type: ignore[no-untyped-def]
    # AutomatonRunner.parameter_values of one entry: s + (e - s) * np.clip(elapsed / d, 0, 1)
    # where d > 0, else s + (e - s) * 1.0 (the same double as s + (e - s)).
    f = 1.0
    if duration > 0.0:
        x = elapsed / duration
        if x != x or (x > 0.0 and x < 1.0):  # np.clip: NaN stays, a value inside is itself
            f = x
        elif x <= 0.0:
            f = 0.0
    return s + (e - s) * f


@jit
def decide_tick(  # type: ignore[no-untyped-def]
    t, mode, entered, row, d, beta, gamma, lost, v_target, omega_target, nearest, alpha, seen, engaged_before, aimed,
    parked_since, parked_before, singular_before, latch, memory, chosen, leader_rows, leader_ref, out, flagged,
    ramps, cols, setpoint, modes, dwell, robots, reach, codes, flags, numbers, edges, program, options, limits,
):
    """TickKernel's decision of one tick over the robots' rows (``fctl.engine.decision``):
    the parameters of each robot's mode (its ramps at ``t - entered``), the set-point and the
    formation error, the guards (``guards.choose``; when one fires, the answer is FIRED and
    nothing after the guards is done), the avoidance band, eq. (12)'s weights, the laws and
    their blend, the leaders' rows and the numerics flags.

    Writes ``out`` (OUT_ROWS + len(PARAM_KEYS), N): v, omega, error, d0, beta0, parked_since,
    then the parameters (scratch); ``flagged`` (FLAG_ROWS, N): singular, engaged, parked. The
    mission's tables (``fctl.engine.decision.DecisionTables``, the arguments from ``ramps``
    on): ``ramps`` (3, rows, keys) the mode table's start, end and duration; ``modes`` (6,
    modes) which laws (serial, parallel, avoid) and which of eq. (12)'s slots (avoid, serial,
    parallel) each mode has; ``robots`` (2, N) followers and robots with a target; the guards'
    program (fctl.automaton.compiled); ``options`` (guarded, stack depth, leader avoids);
    ``limits`` (MIN_COS_BETA, MIN_DISTANCE, PARKED_AFTER). ``leader_ref`` (2, L): the leaders'
    constant (v, omega). The answer's bits: FIRED, NEWS (a robot newly parked or singular: the
    kernel reports it), BANDED (some robot's avoidance band is positive)."""
    n = d.shape[0]
    start, end, duration = ramps[0], ramps[1], ramps[2]
    law_has, slot_has = modes[:3], modes[3:]
    followers, has_target = robots[0], robots[1]
    values = out[OUT_ROWS:]
    guarded, depth, leader_avoids = options[0] != 0, options[1], options[2] != 0
    min_cos, min_distance, parked_after = limits[0], limits[1], limits[2]
    banded = False
    for i in range(n):
        r, elapsed = row[i], t - entered[i]
        for q in range(cols.shape[0]):
            c = cols[q]
            values[q, i] = _ramped(start[r, c], end[r, c], duration[r, c], elapsed)
        c_d0, c_b0 = setpoint[mode[i], 0], setpoint[mode[i], 1]
        out[D0, i] = _ramped(start[r, c_d0], end[r, c_d0], duration[r, c_d0], elapsed)
        out[BETA0, i] = _ramped(start[r, c_b0], end[r, c_b0], duration[r, c_b0], elapsed)
        out[ERROR, i] = error_one(d[i], beta[i], out[D0, i], out[BETA0, i]) if followers[i] else 0.0
        if values[BAND, i] > 0.0:
            banded = True
    if guarded and choose(t, mode, entered, dwell, has_target, nearest, lost, out[ERROR], codes, flags, numbers, edges, program, depth, latch, memory, chosen):
        return FIRED
    news = False
    for i in range(n):
        m = mode[i]
        # ObstacleSensorModel.engaged: with a band, engage inside range - band, hold while in sight.
        engaged = seen[i] and (engaged_before[i] or nearest[i] < reach[i] - values[BAND, i]) if banded else seen[i]
        flagged[ENGAGED, i] = engaged
        w_a, w_s, w_p = weights_one(values[A_S, i], values[B_A, i], slot_has[SLOT_AVOID, m], slot_has[SLOT_SERIAL, m], slot_has[SLOT_PARALLEL, m], engaged)
        v_a = v_s = v_p = 0.0
        o_a = o_s = o_p = 0.0
        singular = False
        if law_has[SERIAL, m]:
            v_s, o_s, singular = serial_one(d[i], beta[i], gamma[i], v_target[i], values[S_D0, i], values[S_B0, i], values[S_K, i], min_cos, min_distance)
        if law_has[PARALLEL, m]:
            v_p, o_p = parallel_one(d[i], beta[i], gamma[i], v_target[i], omega_target[i], values[P_D0, i], values[P_B0, i], values[P_K1, i], values[P_K2, i])
        if law_has[AVOID, m]:
            v_a, o_a = avoid_one(alpha[i], values[A_K1, i], values[A_K2, i])
        out[V, i] = blend_term(w_a, v_a) + blend_term(w_s, v_s) + blend_term(w_p, v_p)
        out[OMEGA, i] = blend_term(w_a, o_a) + blend_term(w_s, o_s) + blend_term(w_p, o_p)
        singular = w_s > 0.0 and singular and aimed[i]
        flagged[SINGULAR, i] = singular
        # TickKernel._report_numerics (numba_twins._parked_flags): v_target is the target's broadcast.
        still = abs(v_target[i]) < 1e-9 and abs(omega_target[i]) < 1e-9
        out[SINCE, i] = parked_since[i] if still else t
        parked = followers[i] and slot_has[SLOT_PARALLEL, m] and (t - out[SINCE, i] >= parked_after)
        flagged[PARKED, i] = parked
        if (parked and not parked_before[i]) or (singular and not singular_before[i]):
            news = True
    for j in range(leader_rows.shape[0]):  # TickKernel._leader_command on constant references
        i = leader_rows[j]
        v_ref, w_ref = leader_ref[0, j], leader_ref[1, j]
        if leader_avoids and slot_has[SLOT_AVOID, mode[i]] and flagged[ENGAGED, i]:
            m = mode[i]
            w_avoid = weights_one(values[A_S, i], values[B_A, i], True, slot_has[SLOT_SERIAL, m], slot_has[SLOT_PARALLEL, m], True)[0]
            v_oa, w_oa = avoid_one(alpha[i], values[A_K1, i], values[A_K2, i])
            v_ref = w_avoid * v_oa + (1 - w_avoid) * v_ref
            w_ref = w_avoid * w_oa + (1 - w_avoid) * w_ref
        out[V, i], out[OMEGA, i] = v_ref, w_ref
    return (NEWS if news else 0) | (BANDED if banded else 0)
