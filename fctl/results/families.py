"""The measures of the formation families (consensus, distance, bearing) over a trajectory:
pure numpy over positions P of shape (T, N, 2), robot i at index i, NaN where a robot has no
row. ``positions(run)`` builds P from a run directory; each measure is what an ``expect``
clause bounds or fits (``fctl.expect``) and what docs/families.md plots.

- displacement error E = P - c - mean(P - c) (c: ``fctl.graph.theory.desired_positions``),
  per robot |e_i| and the team's ||E||_F;
- Laplacian modes: ||V_k V_k^T E||_F for the eigenspace V_k of the k-th distinct Laplacian
  eigenvalue (mode 1 is lambda = 0: E has mean zero, so it is 0 up to rounding);
- distance error |p_a - p_b| - d_ab and bearing error |g_ab - g*_ab| per link (T, M);
- centroid drift |pbar(t) - pbar(t0)| and scale s(t) = sqrt(mean_i |p_i - pbar|^2).

Typical use::

    p = positions(run)
    errors = displacement_error(p, desired_positions(links, n))
    mode_norms(errors, laplacian_modes(links, n))   # (T, K)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from fctl.graph.theory import Eigenspace
from fctl.scenario.links import Links

FloatArray = NDArray[np.float64]


def stacked(x: FloatArray, y: FloatArray) -> FloatArray:
    """(T, N, 2) positions from (T, N) x and y."""
    return np.stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)], axis=-1)


def displacement_error(p: FloatArray, desired: FloatArray) -> FloatArray:
    """(T, N, 2) e = p - c - mean(p - c): how far each robot is from the shape placed at the
    team's current mean offset (what consensus drives to 0)."""
    offset = p - np.asarray(desired, dtype=float)[None, :, :]
    return offset - offset.mean(axis=1, keepdims=True)


def robot_norms(e: FloatArray) -> FloatArray:
    """(T, N) |e_i|."""
    return np.sqrt(np.sum(e * e, axis=-1))


def team_norm(e: FloatArray) -> FloatArray:
    """(T,) ||E||_F over robots and both coordinates."""
    return np.sqrt(np.sum(e * e, axis=(-2, -1)))


def mode_norms(e: FloatArray, modes: Sequence[Eigenspace]) -> FloatArray:
    """(T, K) ||V_k V_k^T E||_F of each eigenspace (= ||V_k^T E||_F, V_k orthonormal)."""
    out = np.empty((e.shape[0], len(modes)))
    for col, mode in enumerate(modes):
        part = np.einsum("nm,tnc->tmc", mode.basis, e)
        out[:, col] = np.sqrt(np.sum(part * part, axis=(-2, -1)))
    return out


def _ends(links: Links) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    pairs = np.array(links.pairs(), dtype=np.intp).reshape(-1, 2)
    return pairs[:, 0], pairs[:, 1]


def distance_error(p: FloatArray, links: Links) -> FloatArray:
    """(T, M) |p_a - p_b| - d_ab per link, signed (positive: too far apart)."""
    a, b = _ends(links)
    d = np.array([k.d for k in links.resolved()], dtype=float)
    return np.linalg.norm(p[:, b] - p[:, a], axis=-1) - d[None, :]


def bearing_error(p: FloatArray, links: Links) -> FloatArray:
    """(T, M) |g_ab - g*_ab| per link: g_ab the unit vector from a to b, g*_ab the desired one
    (a chord of the unit circle: 2 sin(angle / 2), the angle between them for small errors)."""
    a, b = _ends(links)
    want = np.array([[math.cos(k.bearing), math.sin(k.bearing)] for k in links.resolved()]).reshape(-1, 2)
    z = p[:, b] - p[:, a]
    g = z / np.linalg.norm(z, axis=-1, keepdims=True)
    return np.linalg.norm(g - want[None, :, :], axis=-1)


def link_rms(values: FloatArray) -> FloatArray:
    """(T,) root mean square over links of (T, M) per-link errors."""
    return np.sqrt(np.mean(values * values, axis=-1))


def centroid_drift(p: FloatArray) -> FloatArray:
    """(T,) |pbar(t) - pbar(t0)|, t0 the first sample."""
    centroid = p.mean(axis=1)
    return np.linalg.norm(centroid - centroid[:1], axis=-1)


def scale(p: FloatArray) -> FloatArray:
    """(T,) s = sqrt(mean_i |p_i - pbar|^2), the formation's RMS distance to its centroid."""
    offset = p - p.mean(axis=1, keepdims=True)
    return np.sqrt(np.mean(np.sum(offset * offset, axis=-1), axis=-1))


def scale_change(p: FloatArray) -> FloatArray:
    """(T,) s(t) - s(t0)."""
    s = scale(p)
    return s - s[:1]
