"""Obstacle contours from a fan of range rays, and the angle alpha of eq. (11).

Pure numpy over all robots at once: no PyBullet here, so it is tested against analytic walls.

The contour is piece-wise linear. Hits are split into runs wherever two neighbouring rays do not
both hit, their hit points lie more than ``gap`` apart, or the polyline turns by more than
``corner`` (split); within a run, the tangent at a point is the total-least-squares line
through the run's hits within ``window`` rays of it (merge), which averages out range noise.

alpha is the heading minus the orientation theta0 of the contour where the heading ray meets
it; the tangent is oriented with the obstacle on its left, so theta0 + pi/2 points into the
obstacle. When the heading ray meets no piece of contour (the robot faces away, or the hit
lies outside the fan), the piece nearest the robot is used, extended as a line: this is the
"sufficiently long and linear" contour of Proposition 3, and gives alpha in (pi, 2 pi).

Typical use::

    alpha, seen = contour_alpha(angles, ranges, hit)   # angles (R,), ranges and hit (N, R)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.geometry import FloatArray

GAP = 0.25  # m: hit points further apart than this belong to different objects
CORNER = np.deg2rad(35.0)  # a bend sharper than this starts a new straight piece
WINDOW = 2  # rays on each side used in the least-squares tangent


def _runs(points: FloatArray, hit: NDArray[np.bool_], gap: float, corner: float) -> NDArray[np.int64]:
    """Run labels (N, R): equal labels are one straight piece of contour; -1 where no hit."""
    seg = points[:, 1:, :] - points[:, :-1, :]
    seg_len = np.linalg.norm(seg, axis=-1)
    joined = hit[:, 1:] & hit[:, :-1] & (seg_len <= gap)
    # A bend at ray k (between segment k-1 and segment k) breaks the run there.
    heading = np.arctan2(seg[..., 1], seg[..., 0])
    turn = np.abs(np.angle(np.exp(1j * (heading[:, 1:] - heading[:, :-1]))))
    bend = np.zeros_like(joined)
    bend[:, 1:] = joined[:, 1:] & joined[:, :-1] & (turn > corner)
    breaks = ~joined | bend
    label = np.concatenate(
        [np.zeros((len(hit), 1), dtype=np.int64), np.cumsum(breaks, axis=1)], axis=1
    )
    # A bend belongs to both pieces; give the corner point to the piece it starts.
    return np.where(hit, label, -1)


def contour_alpha(
    angles: FloatArray,
    ranges: FloatArray,
    hit: NDArray[np.bool_],
    gap: float = GAP,
    corner: float = CORNER,
    window: int = WINDOW,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """alpha in [0, 2 pi) per robot, and whether any contour was seen.

    ``angles`` are the ray directions in the robot frame (increasing, 0 = heading),
    ``ranges`` the hit distances from the robot centre and ``hit`` which rays hit.
    Robots that see nothing get alpha = 0 and seen = False.
    """
    if fast.ON and window <= fast.twins.CONTOUR_MAX_WINDOW:  # type: ignore[union-attr]
        tw: Any = fast.twins
        return tw.contour_alpha(angles, ranges, hit, gap, corner, window)  # type: ignore[no-any-return]
    n, r = ranges.shape
    seen: NDArray[np.bool_] = np.asarray(hit.any(axis=1), dtype=bool)
    alpha = np.zeros(n)
    # Only robots that see something need a contour; in open terrain that is few of them.
    rows_seen = np.flatnonzero(seen)
    if len(rows_seen) == 0:
        return alpha, seen
    if len(rows_seen) < n:
        sub, _ = contour_alpha(angles, ranges[rows_seen], hit[rows_seen], gap, corner, window)
        alpha[rows_seen] = sub
        return alpha, seen
    pts = np.stack([ranges * np.cos(angles), ranges * np.sin(angles)], axis=-1)
    label = _runs(pts, hit, gap, corner)

    # Where does the heading ray (the robot-frame +x axis) cross the polyline of each run?
    a, b = pts[:, :-1, :], pts[:, 1:, :]
    same = (label[:, :-1] == label[:, 1:]) & (label[:, :-1] >= 0)
    ay, by = a[..., 1], b[..., 1]
    crosses = same & (ay * by <= 0.0) & (ay != by)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] - ay * (b[..., 0] - a[..., 0]) / (by - ay)
    crosses &= x_cross > 0.0
    x_cross = np.where(crosses, x_cross, np.inf)
    # One ray has no segment: nothing to cross (argmin of no segments would raise).
    seg_k = np.argmin(x_cross, axis=1) if r > 1 else np.zeros(n, dtype=np.int64)
    meets = np.isfinite(x_cross[np.arange(n), seg_k]) if r > 1 else np.zeros(n, dtype=bool)

    # Otherwise: the hit nearest the robot.
    near_k = np.argmin(np.where(hit, ranges, np.inf), axis=1)
    centre = np.where(meets, seg_k, near_k)

    # Least-squares tangent over the centre's run within the window.
    offsets = np.arange(-window, window + 2)
    idx = np.clip(centre[:, None] + offsets[None, :], 0, r - 1)
    rows = np.arange(n)[:, None]
    centre_label = label[np.arange(n), centre]
    use = (label[rows, idx] == centre_label[:, None]) & (centre_label[:, None] >= 0)
    # Drop duplicates created by clipping at the ends of the fan.
    dup = np.zeros_like(use)
    dup[:, 1:] = idx[:, 1:] == idx[:, :-1]
    use &= ~dup
    w = use.astype(float)
    cnt = np.maximum(w.sum(axis=1), 1.0)
    p = pts[rows, idx]
    mean = (w[..., None] * p).sum(axis=1) / cnt[:, None]
    q = p - mean[:, None, :]
    sxx = (w * q[..., 0] ** 2).sum(axis=1)
    syy = (w * q[..., 1] ** 2).sum(axis=1)
    sxy = (w * q[..., 0] * q[..., 1]).sum(axis=1)
    direction = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    # One hit alone has no direction: the contour is taken square to that ray.
    single = w.sum(axis=1) < 2
    ray_dir = angles[centre]
    direction = np.where(single, ray_dir + np.pi / 2, direction)
    # Orient the normal towards the robot (the origin); tangent = normal + pi/2.
    normal = direction + np.pi / 2
    towards = -(np.cos(normal) * mean[:, 0] + np.sin(normal) * mean[:, 1])
    normal = np.where(towards >= 0.0, normal, normal + np.pi)
    theta0 = normal + np.pi / 2
    return np.asarray(np.mod(-theta0, 2.0 * np.pi), dtype=float), seen


def fan_angles(rays: int, fov: float) -> FloatArray:
    """Ray directions of a fan centred on the heading, in increasing order."""
    if rays == 1:
        return np.zeros(1)
    return np.linspace(-fov / 2.0, fov / 2.0, rays)
