"""Parallel tracking: eq. (7)-(8) (Theorems 1-3) and the alternative law eq. (10) (Prop. 2).

Side convention: beta0 = +pi/2 puts the target on the follower's left (the follower drives on
its target's right), the case the paper analyses. beta0 = -pi/2 is its mirror image, obtained
by reflecting the plane: beta -> -beta, gamma -> -gamma, omega -> -omega. The mirror law holds
its equilibrium for a target turning clockwise (omega_T < 0); see docs/paper-notes.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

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


@register_law(
    "parallel",
    slot="parallel",
    setpoint=True,
    params={
        "d0": Param(0.8, "length", "positive", "desired distance to the target"),
        "beta0": Param(math.pi / 2, "angle", "side", _SIDE),
        "k1": Param(1.0, "none", "positive", "distance gain of eq. (8)"),
        "k2": Param(1.0, "none", "positive", "bearing gain of eq. (8)"),
    },
    doc="parallel tracking, eq. (7)-(8): the target held abeam at d0 (Theorems 1-3)",
)
def parallel_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    return parallel(
        x.d, x.beta, x.gamma, x.v_target, x.omega_target, p["d0"], p["beta0"], p["k1"], p["k2"]
    )


@register_law(
    "parallel10",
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
)
def parallel10_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    return parallel_eq10(
        x.d, x.beta, x.gamma, x.v_target, p["d0"], p["beta0"],
        p["c1"], p["c2"], p["c3"], p["c4"], p["c5"],
    )  # fmt: skip
