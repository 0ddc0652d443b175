"""Planar geometry shared by sensing, controllers and analysis: angles and relative states.

Conventions (docs/paper-notes.md): robot i follows target j. d is the distance between their
centres; beta the angle from i's heading to the ray i -> j, counter-clockwise positive; gamma
= theta_i - theta_j. All angles are wrapped to (-pi, pi].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast

FloatArray = NDArray[np.float64]


def wrap(angle: FloatArray | float) -> FloatArray:
    """Wrap angles to (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return wrapped


_TWO_PI = 2.0 * math.pi


def wrap_float(angle: float) -> float:
    """``wrap`` of one Python float, bit for bit: float ``%`` is numpy's ``mod`` (fmod, then
    the divisor's sign, a zero remainder signed as the divisor; CPython and numpy spell it alike)."""
    return math.pi - (math.pi - angle) % _TWO_PI


def relative_state(
    poses: FloatArray, targets: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """True (d, beta, gamma) of every robot with respect to its target.

    ``poses`` is (N, 3) of (x, y, theta); ``targets[i]`` is the index robot i follows, or -1.
    Rows of robots without a target hold d = 0, beta = 0, gamma = 0.
    """
    if fast.ON and targets.dtype == np.int64:
        tw: Any = fast.twins
        dx, dy, d, gamma = tw.relative_first(poses, targets)
        return d, tw.relative_bearing(np.arctan2(dy, dx), poses, targets), gamma
    has = targets >= 0
    j = np.where(has, targets, np.arange(len(targets)))
    dx = poses[j, 0] - poses[:, 0]
    dy = poses[j, 1] - poses[:, 1]
    d = np.hypot(dx, dy)
    beta = wrap(np.arctan2(dy, dx) - poses[:, 2])
    gamma = wrap(poses[:, 2] - poses[j, 2])
    zero = np.zeros_like(d)
    return np.where(has, d, zero), np.where(has, beta, zero), np.where(has, gamma, zero)


def body_frame_error(
    d: FloatArray, beta: FloatArray, d0: FloatArray, beta0: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The target's position in the follower's frame minus where it should be.

    The components d cos(beta) - d0 cos(beta0) and d sin(beta) - d0 sin(beta0); under serial
    tracking, eq. (3), both decay as exp(-k t).
    """
    ex = d * np.cos(beta) - d0 * np.cos(beta0)
    ey = d * np.sin(beta) - d0 * np.sin(beta0)
    return ex, ey


def point_segment_distance(
    points: FloatArray, a: FloatArray, b: FloatArray
) -> FloatArray:
    """Distances (P, S) from P points (P, 2) to S segments with ends a, b (S, 2)."""
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("psk,sk->ps", ap, ab) / denom[None, :], 0.0, 1.0)
    closest = a[None, :, :] + t[..., None] * ab[None, :, :]
    return np.linalg.norm(points[:, None, :] - closest, axis=-1)
