"""The regularised automaton's blended vector field, eq. (12).

f_A = beta_a (alpha_s f_OA + (1 - alpha_s) f_ST) + (1 - beta_a) f_PT. A mode that lacks a term
behaves as if its weight were forced: no parallel term means beta_a = 1, no serial term means
alpha_s = 1, no avoidance term (or no contour in sight) means alpha_s = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray


@dataclass(frozen=True)
class BlendWeights:
    """Per-robot weights of the avoidance, serial and parallel terms; they sum to 1."""

    avoid: FloatArray
    serial: FloatArray
    parallel: FloatArray


def blend_weights(
    alpha_s: FloatArray,
    beta_a: FloatArray,
    has_avoid: NDArray[np.bool_],
    has_serial: NDArray[np.bool_],
    has_parallel: NDArray[np.bool_],
    contour_seen: NDArray[np.bool_],
) -> BlendWeights:
    """Weights of eq. (12) per robot, with absent terms handled as documented above."""
    a_s = np.clip(alpha_s, 0.0, 1.0)
    b_a = np.clip(beta_a, 0.0, 1.0)
    avoid_on = has_avoid & contour_seen
    a_s = np.where(avoid_on, np.where(has_serial, a_s, 1.0), 0.0)
    b_a = np.where(has_parallel, np.where(avoid_on | has_serial, b_a, 0.0), 1.0)
    w_avoid = b_a * a_s
    w_serial = b_a * (1.0 - a_s)
    w_parallel = 1.0 - b_a
    # A mode with only an avoidance term and no contour in sight has nothing to do: hold still.
    nothing = ~(avoid_on | has_serial | has_parallel)
    w_serial = np.where(nothing, 0.0, w_serial)
    return BlendWeights(avoid=w_avoid, serial=w_serial, parallel=w_parallel)
