"""Parallel tracking: eq. (7)-(8) (Theorems 1-3) and the alternative law eq. (10) (Prop. 2).

Side convention: beta0 = +pi/2 puts the target on the follower's left (the follower drives on
its target's right), the case the paper analyses. beta0 = -pi/2 is its mirror image, obtained
by reflecting the plane: beta -> -beta, gamma -> -gamma, omega -> -omega. The mirror law holds
its equilibrium for a target turning clockwise (omega_T < 0); see docs/paper-notes.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl import fast
from fctl.geometry import FloatArray, wrap
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law


def _side(beta0: FloatArray) -> FloatArray:
    return np.where(np.asarray(beta0) < 0.0, -1.0, 1.0)


def parallel(
    d: FloatArray,
    beta: FloatArray,
    gamma: FloatArray,
    v_target: FloatArray,
    omega_target: FloatArray,
    d0: FloatArray,
    beta0: FloatArray,
    k1: FloatArray,
    k2: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Eq. (7) with C0 of eq. (8), its missing parenthesis closed after the k2 term."""
    s = _side(beta0)
    # Reflect into the paper's frame (target on the left), apply the law, reflect back.
    b = s * beta
    g = s * gamma
    w_t = s * omega_target
    v = v_target + w_t * d0 - d0 * (g + k1 * (d - d0) + k2 * wrap(b - np.pi / 2))
    omega = w_t - g
    return v, s * omega


def parallel_eq10(
    d: FloatArray,
    beta: FloatArray,
    gamma: FloatArray,
    v_target: FloatArray,
    d0: FloatArray,
    beta0: FloatArray,
    c1: FloatArray,
    c2: FloatArray,
    c3: FloatArray,
    c4: FloatArray,
    c5: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Eq. (10), with Delta d = d - d0 and Delta beta = beta - pi/2 (mirrored for beta0 < 0)."""
    s = _side(beta0)
    b = s * beta
    g = s * gamma
    dbeta = wrap(b - np.pi / 2)
    v = v_target + c1 * (d - d0) * np.cos(b) - c2 * dbeta
    omega = c3 * dbeta - c4 * (d0 - d * np.sin(b)) - c5 * g
    return v, s * omega


_SIDE = "+90deg: target on the left; -90deg: on the right"
_SIDE_TEXT = {1.0: "+90deg", -1.0: "-90deg"}


# ---- the paper's theorems, checked by `fctl check` on every mode using these laws --------------
# ``term`` is the checker's view of one mode's term (fctl.dsl.check_modes.TermCheck): the SI
# values a parameter takes, the leader's schedule (segments of t, v, omega) and waypoints.


def check_parallel(term: Any) -> None:
    """Eq. (7)-(8) converge only while the leader turns towards the followers' side."""
    ctx = term.ctx
    sides = {math.copysign(1.0, b) for b in term.values("beta0") if b != 0.0}
    if ctx.waypoints is not None:
        term.warning(
            "theorem",
            "parallel tracking behind a waypoint leader: its turn rate changes sign, and "
            "eq. (7)-(8) converge only while it turns towards the followers' side (Theorems 1-2)",
            hint="the error stays bounded at best; check it with 'expect error < ...'",
        )
        return
    for side in sorted(sides):
        side_text = _SIDE_TEXT[side]
        wrong = [s for s in ctx.segments if s.omega * side < 0.0]
        straight = [s for s in ctx.segments if s.omega == 0.0]
        want = "omega > 0" if side > 0 else "omega < 0"
        if wrong:
            s = wrong[0]
            term.warning(
                "theorem",
                f"parallel tracking with beta0={side_text} while the leader turns omega={s.omega:g} rad/s "
                f"(from t={s.t:g} s) is outside Theorems 1-2, which need {want} on this side: "
                "the formation may diverge",
                hint=f"put the followers on the other side (beta0={_SIDE_TEXT[-side]}) or use serial tracking",
            )
        elif straight:
            s = straight[0]
            term.warning(
                "theorem",
                f"parallel tracking with beta0={side_text} behind a leader driving straight "
                f"(omega=0 from t={s.t:g} s) keeps only a bounded error (Theorem 3); "
                f"convergence (Theorems 1-2) needs {want}",
                hint="parallel10 (eq. (10), Proposition 2) converges for a straight leader",
            )
        # A leader turning in place (v = 0, omega != 0) is still stabilised (Theorem 1 needs only
        # omega > 0); a parked or reversing one is not.
        slow = [s for s in ctx.segments if s.v < 0.0 or (s.v == 0.0 and s.omega == 0.0)]
        if slow:
            term.warning(
                "theorem",
                f"parallel tracking needs a moving leader; it has v={slow[0].v:g} m/s, omega={slow[0].omega:g} rad/s from t={slow[0].t:g} s",
                hint="a parallel formation cannot stand still (the paper, Sect. 1)",
            )


def check_parallel10(term: Any) -> None:
    """Eq. (10) needs a moving leader whose turning dies out (Proposition 2), and c2 > 0."""
    ctx = term.ctx
    if ctx.segments:
        slow = [s for s in ctx.segments if s.v <= 0.0]
        if slow:
            term.warning(
                "theorem",
                f"eq. (10) needs the leader's speed bounded away from 0 (Proposition 2); "
                f"it has v={slow[0].v:g} m/s from t={slow[0].t:g} s",
            )
        last = ctx.segments[-1]
        if last.omega != 0.0:
            term.warning(
                "theorem",
                f"eq. (10) needs the leader's turning to die out (Proposition 2: the integral of "
                f"omega^2 is finite), but it turns omega={last.omega:g} rad/s for ever from t={last.t:g} s",
                hint="parallel (eq. (7)-(8)) converges for a leader turning at a constant rate",
            )
    if 0.0 in term.values("c2"):
        term.warning(
            "theorem",
            "c2=0 is allowed by Proposition 2, but the linearised closed loop then has a zero "
            "eigenvalue: a follower ahead of its slot is thrown off, one behind it closes in only "
            "like 1/t: choose c2 > 0",
            hint="derivation in docs/paper-notes.md",
        )


@register_law(
    "parallel",
    own_rows=True,
    compilable=True,
    slot="parallel",
    setpoint=True,
    params={
        "d0": Param(0.8, "length", "positive", "desired distance to the target"),
        "beta0": Param(math.pi / 2, "angle", "side", _SIDE),
        "k1": Param(1.0, "none", "positive", "distance gain of eq. (8)"),
        "k2": Param(1.0, "none", "positive", "bearing gain of eq. (8)"),
    },
    doc="parallel tracking, eq. (7)-(8): the target held abeam at d0 (Theorems 1-3)",
    check=check_parallel,
)
def parallel_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    if fast.ON:
        tw: Any = fast.twins
        return tw.parallel(x.d, x.beta, x.gamma, x.v_target, x.omega_target, p["d0"], p["beta0"], p["k1"], p["k2"])  # type: ignore[no-any-return]
    return parallel(
        x.d, x.beta, x.gamma, x.v_target, x.omega_target, p["d0"], p["beta0"], p["k1"], p["k2"]
    )


@register_law(
    "parallel10",
    own_rows=True,
    slot="parallel",
    setpoint=True,
    params={
        "d0": Param(0.8, "length", "positive", "desired distance to the target"),
        "beta0": Param(math.pi / 2, "angle", "side", "+90deg or -90deg, as for parallel"),
        "c1": Param(1.0, "none", "positive", "gain c1 of eq. (10)"),
        "c2": Param(0.5, "none", "nonnegative", "gain c2 of eq. (10)"),
        "c3": Param(1.0, "none", "positive", "gain c3 of eq. (10)"),
        "c4": Param(1.0, "none", "positive", "gain c4 of eq. (10)"),
        "c5": Param(1.0, "none", "positive", "gain c5 of eq. (10)"),
    },
    doc="parallel tracking by eq. (10), without the target's turn rate (Proposition 2)",
    check=check_parallel10,
)
def parallel10_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    return parallel_eq10(
        x.d, x.beta, x.gamma, x.v_target, p["d0"], p["beta0"],
        p["c1"], p["c2"], p["c3"], p["c4"], p["c5"],
    )  # fmt: skip
