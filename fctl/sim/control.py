"""One control tick's commands for all robots: the active mode's blended vector field.

Pure numpy: measured relative states and per-robot parameters in, (v, omega) out. The
behaviour terms are evaluated for every robot and mixed with the per-robot weights of eq. (12),
so robots in different modes are handled without branching on robots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.controllers import avoid, blend_weights, parallel, parallel_eq10, serial
from fctl.controllers.serial import MIN_COS_BETA, MIN_DISTANCE
from fctl.geometry import FloatArray


@dataclass
class TermInputs:
    d: FloatArray
    beta: FloatArray
    gamma: FloatArray
    v_target: FloatArray
    omega_target: FloatArray
    alpha: FloatArray
    contour_seen: NDArray[np.bool_]


def set_point(params: dict[str, FloatArray], has_parallel: NDArray[np.bool_], has_p10: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """The (d0, beta0) a robot's mode asks for: its parallel term's, else its serial term's."""
    d0 = np.where(has_p10, params["parallel10.d0"], np.where(has_parallel, params["parallel.d0"], params["serial.d0"]))
    beta0 = np.where(
        has_p10,
        params["parallel10.beta0"],
        np.where(has_parallel, params["parallel.beta0"], params["serial.beta0"]),
    )
    return d0, beta0


def blended_command(
    x: TermInputs,
    params: dict[str, FloatArray],
    has: dict[str, NDArray[np.bool_]],
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """(v, omega) per robot and a flag for robots whose serial term hit its singular set.

    A law no robot's mode uses this tick is not evaluated (its weight is zero everywhere).
    """
    zero = np.zeros_like(x.d)
    v_st = w_st = v_par = w_par = v_oa = w_oa = zero
    if has["serial"].any():
        v_st, w_st = serial(
            x.d, x.beta, x.gamma, x.v_target, params["serial.d0"], params["serial.beta0"], params["serial.k"]
        )
    use10 = has["parallel10"]
    if (has["parallel"] & ~use10).any():
        v_par, w_par = parallel(
            x.d,
            x.beta,
            x.gamma,
            x.v_target,
            x.omega_target,
            params["parallel.d0"],
            params["parallel.beta0"],
            params["parallel.k1"],
            params["parallel.k2"],
        )
    if use10.any():
        v_10, w_10 = parallel_eq10(
            x.d,
            x.beta,
            x.gamma,
            x.v_target,
            params["parallel10.d0"],
            params["parallel10.beta0"],
            params["parallel10.c1"],
            params["parallel10.c2"],
            params["parallel10.c3"],
            params["parallel10.c4"],
            params["parallel10.c5"],
        )
        v_par = np.where(use10, v_10, v_par)
        w_par = np.where(use10, w_10, w_par)
    if has["avoid"].any():
        v_oa, w_oa = avoid(x.alpha, params["avoid.k1"], params["avoid.k2"])
    w = blend_weights(
        params["alpha_s"],
        params["beta_a"],
        has["avoid"],
        has["serial"],
        has["parallel"] | use10,
        x.contour_seen,
    )
    # Terms with zero weight must not leak a non-finite value into the sum.
    v = _mix(w.avoid, v_oa) + _mix(w.serial, v_st) + _mix(w.parallel, v_par)
    omega = _mix(w.avoid, w_oa) + _mix(w.serial, w_st) + _mix(w.parallel, w_par)
    singular = (w.serial > 0) & ((np.abs(np.cos(x.beta)) < MIN_COS_BETA) | (x.d < MIN_DISTANCE))
    return v, omega, singular


def _mix(weight: FloatArray, term: FloatArray) -> FloatArray:
    return np.where(weight > 0.0, weight * np.where(np.isfinite(term), term, 0.0), 0.0)
