"""Helpers of the theory tests: placing formations by relative state, fitting decay rates, and the
paper's closed-loop dynamics written out independently of the simulator.

Imported by the test modules of this folder (pytest puts the folder on ``sys.path``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from fctl.geometry import FloatArray


def place(
    target: Sequence[float], d: float, beta: float, gamma: float
) -> tuple[float, float, float]:
    """The pose of a follower that sees ``target`` at distance d, bearing beta, with
    gamma = theta_follower - theta_target (the conventions of docs/paper-notes.md)."""
    xj, yj, tj = target
    ti = tj + gamma
    return (xj - d * math.cos(ti + beta), yj - d * math.sin(ti + beta), ti)


def chain_poses(
    relative: Sequence[tuple[float, float, float]], leader: Sequence[float] = (0.0, 0.0, 0.0)
) -> list[tuple[float, float, float]]:
    """Poses of a chain: the leader, then one follower per (d, beta, gamma) behind the previous."""
    poses = [tuple(float(c) for c in leader)]
    for d, beta, gamma in relative:
        poses.append(place(poses[-1], d, beta, gamma))
    return poses  # type: ignore[return-value]


def fit_decay_rate(t: FloatArray, x: FloatArray, decades: float = 2.0) -> float:
    """Rate lambda of a least-squares fit |x| ~ C exp(-lambda t), over the first ``decades``
    of decay of |x| (from t = 0 to where |x| first drops below |x(0)| 10^-decades)."""
    mag = np.abs(np.asarray(x, dtype=float))
    below = np.flatnonzero(mag < mag[0] * 10.0 ** (-decades))
    end = int(below[0]) if len(below) else len(mag)
    if end < 3:
        raise ValueError("too few samples before the signal decayed")
    slope = np.polyfit(t[:end], np.log(mag[:end]), 1)[0]
    return float(-slope)


def eq2_rates(
    d: float, beta: float, gamma: float, v: float, omega: float, v_t: float, omega_t: float
) -> FloatArray:
    """(d', beta', gamma') of eq. (2) for a follower at (d, beta, gamma) driving (v, omega)
    behind a target driving (v_t, omega_t); alpha = pi - gamma - beta."""
    alpha = math.pi - gamma - beta
    return np.array(
        [
            -v * math.cos(beta) - v_t * math.cos(alpha),
            -omega + v / d * math.sin(beta) - v_t / d * math.sin(alpha),
            omega - omega_t,
        ]
    )


def jacobian(f: Callable[[FloatArray], FloatArray], x0: FloatArray, h: float = 1e-6) -> FloatArray:
    """Central-difference Jacobian of f at x0."""
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for j in range(len(x0)):
        e = np.zeros_like(x0)
        e[j] = h
        cols.append((f(x0 + e) - f(x0 - e)) / (2.0 * h))
    return np.column_stack(cols)


# The per-tick arrays of fctl.sim.loop.Results; the float ones are those that must stay finite.
RESULT_ARRAYS = (
    "t",
    "poses",
    "v",
    "omega",
    "d",
    "beta",
    "gamma",
    "d_meas",
    "beta_meas",
    "gamma_meas",
    "lost",
    "mode",
    "d0",
    "beta0",
)
FLOAT_RESULT_ARRAYS = tuple(a for a in RESULT_ARRAYS if a not in ("lost", "mode"))
