"""Parallel tracking: eq. (7)-(8) (Theorems 1-3) and the alternative law eq. (10) (Prop. 2).

Side convention: beta0 = +pi/2 puts the target on the follower's left (the follower drives on
its target's right), the case the paper analyses. beta0 = -pi/2 is its mirror image, obtained
by reflecting the plane: beta -> -beta, gamma -> -gamma, omega -> -omega. The mirror law holds
its equilibrium for a target turning clockwise (omega_T < 0); see docs/paper-notes.md.
"""

from __future__ import annotations

import numpy as np

from fctl.geometry import FloatArray, wrap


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
