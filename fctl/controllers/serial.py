"""Serial tracking, eq. (3) of the paper (Proposition 1).

The law is an exact linearisation of the target's position in the follower's body frame:
both components of (d cos beta, d sin beta) - (d0 cos beta0, d0 sin beta0) obey x' = -k x,
whatever the target does, provided the follower knows the target's speed (communicated).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl import fast
from fctl.geometry import FloatArray
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law

# cos(beta) and d are floored at these magnitudes so that v and omega stay finite near the
# singular set |beta| = pi/2 or d = 0; the law itself is only defined away from it (Sect. 3.1).
MIN_COS_BETA = 1e-3
MIN_DISTANCE = 1e-3


def serial(
    d: FloatArray,
    beta: FloatArray,
    gamma: FloatArray,
    v_target: FloatArray,
    d0: FloatArray,
    beta0: FloatArray,
    k: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Commands (v, omega) of eq. (3) for followers at (d, beta, gamma) from their targets."""
    cos_b = np.cos(beta)
    cos_b = np.where(np.abs(cos_b) < MIN_COS_BETA, np.copysign(MIN_COS_BETA, cos_b), cos_b)
    d_safe = np.maximum(d, MIN_DISTANCE)
    k_safe = np.maximum(k, 1e-12)
    v = k / cos_b * (d - d0 * np.cos(beta - beta0) + v_target / k_safe * np.cos(gamma + beta))
    omega = k / (d_safe * cos_b) * (
        d * np.sin(beta) - d0 * np.sin(beta0) - v_target / k_safe * np.sin(gamma)
    )
    return v, omega


@register_law(
    "serial",
    own_rows=True,
    compilable=True,
    slot="serial",
    setpoint=True,
    params={
        "d0": Param(0.8, "length", "positive", "desired distance to the target"),
        "beta0": Param(
            0.0,
            "angle",
            "serial_beta0",
            "desired bearing of the target",
        ),
        "k": Param(0.5, "none", "positive", "convergence rate of eq. (3), 1/s"),
    },
    doc="serial tracking, eq. (3): exponential convergence to (d0, beta0) at rate k",
)
def serial_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    if fast.ON:
        tw: Any = fast.twins
        return tw.serial(x.d, x.beta, x.gamma, x.v_target, p["d0"], p["beta0"], p["k"], MIN_COS_BETA, MIN_DISTANCE)  # type: ignore[no-any-return]
    v, omega = serial(x.d, x.beta, x.gamma, x.v_target, p["d0"], p["beta0"], p["k"])
    singular = (np.abs(np.cos(x.beta)) < MIN_COS_BETA) | (x.d < MIN_DISTANCE)
    return v, omega, singular
