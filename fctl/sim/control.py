"""One control tick's commands for all robots: the active mode's blended vector field.

Pure numpy: measured relative states and per-robot parameters in, (v, omega) out. Every law a
robot's mode uses this tick is looked up in the law registry (``fctl.registry``) and evaluated
over all robots; its result counts for the robots whose mode has it, in the term of eq. (12)
its ``slot`` names. The terms are then mixed with the per-robot weights of eq. (12), so robots
in different modes are handled without branching on robots.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from fctl.controllers import blend_weights
from fctl.geometry import FloatArray
from fctl.registry.laws import SLOTS, LawInputs, get_law

BoolArray = NDArray[np.bool_]


def slot_masks(has: Mapping[str, BoolArray], n: int) -> dict[str, BoolArray]:
    """Per slot of eq. (12), which robots' modes have a law in it."""
    out: dict[str, BoolArray] = {s: np.zeros(n, dtype=bool) for s in SLOTS}
    for name, mask in has.items():
        slot = get_law(name).slot
        out[slot] = out[slot] | mask
    return out


def set_point(
    params: Mapping[str, FloatArray], has: Mapping[str, BoolArray]
) -> tuple[FloatArray, FloatArray]:
    """The (d0, beta0) a robot's mode asks for: its parallel term's, else its serial term's.

    A mode without a tracking law reports the serial law's defaults (what plots and the
    ``converged`` guard compare against).
    """
    d0, beta0 = params["serial.d0"], params["serial.beta0"]
    for slot in ("serial", "parallel"):
        for name, mask in has.items():
            law = get_law(name)
            if law.setpoint and law.slot == slot:
                d0 = np.where(mask, params[f"{name}.d0"], d0)
                beta0 = np.where(mask, params[f"{name}.beta0"], beta0)
    return d0, beta0


def law_values(name: str, params: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    """One law's parameters by their own names (``k``, not ``serial.k``)."""
    return {p: params[f"{name}.{p}"] for p in get_law(name).params}


def blended_command(
    x: LawInputs,
    params: Mapping[str, FloatArray],
    has: Mapping[str, BoolArray],
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """(v, omega) per robot and a flag for robots whose active law hit its singular set.

    A law no robot's mode uses this tick is not evaluated (its weight is zero everywhere).
    """
    n = len(x.d)
    zero = np.zeros(n)
    v_slot = dict.fromkeys(SLOTS, zero)
    w_slot = dict.fromkeys(SLOTS, zero)
    singular_slot = {s: np.zeros(n, dtype=bool) for s in SLOTS}
    for name, mask in has.items():
        if not mask.any():
            continue
        law = get_law(name)
        v, w, singular = law.evaluate(x, law_values(name, params))
        v_slot[law.slot] = np.where(mask, v, v_slot[law.slot])
        w_slot[law.slot] = np.where(mask, w, w_slot[law.slot])
        if singular is not None:
            singular_slot[law.slot] = singular_slot[law.slot] | (mask & singular)
    on = slot_masks(has, n)
    weights = blend_weights(
        params["alpha_s"], params["beta_a"], on["avoid"], on["serial"], on["parallel"], x.contour_seen
    )
    w_by_slot = {"avoid": weights.avoid, "serial": weights.serial, "parallel": weights.parallel}
    # Terms with zero weight must not leak a non-finite value into the sum.
    v_out = _mix(weights.avoid, v_slot["avoid"]) + _mix(weights.serial, v_slot["serial"]) + _mix(weights.parallel, v_slot["parallel"])
    w_out = _mix(weights.avoid, w_slot["avoid"]) + _mix(weights.serial, w_slot["serial"]) + _mix(weights.parallel, w_slot["parallel"])
    singular_out = np.zeros(n, dtype=bool)
    for s in SLOTS:
        singular_out |= (w_by_slot[s] > 0) & singular_slot[s]
    return v_out, w_out, singular_out


def _mix(weight: FloatArray, term: FloatArray) -> FloatArray:
    return np.where(weight > 0.0, weight * np.where(np.isfinite(term), term, 0.0), 0.0)
