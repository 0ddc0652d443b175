"""Cameras for off-screen renders, and projecting world points to pixels with their matrices.

Matrices are OpenGL-style 4x4, stored column-major as 16 floats: the format PyBullet's
``computeViewMatrix`` / ``computeProjectionMatrixFOV`` return and ``getCameraImage`` takes.
They are built here with numpy (the same formulas as PyBullet's), so a camera and ``project``
need no physics client and ``project`` agrees with the rendered image by construction.

Typical use::

    cam = top_camera((xmin, xmax, ymin, ymax), 320, 240)
    px = project(points_world, cam.view, cam.proj, cam.width, cam.height)   # (P, 2) pixels
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from fctl.geometry import FloatArray

# Vertical field of view of both cameras: 45 deg is a "normal" lens, so perspective distortion
# of a top view stays small while the camera is still close enough for the tiny renderer's
# depth precision.
TOP_FOV_DEG = 45.0
CHASE_FOV_DEG = 60.0


@dataclass(frozen=True)
class Camera:
    """A view and projection matrix (column-major 16 floats each) for an image size."""

    view: tuple[float, ...]
    proj: tuple[float, ...]
    width: int
    height: int


def _column_major(m: FloatArray) -> tuple[float, ...]:
    return tuple(float(v) for v in m.T.reshape(-1))


def _matrix(flat: Sequence[float]) -> FloatArray:
    return np.asarray(flat, dtype=float).reshape(4, 4).T


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike) -> tuple[float, ...]:
    """The view matrix of a camera at ``eye`` looking at ``target`` (gluLookAt)."""
    e, c, u = (np.asarray(v, dtype=float) for v in (eye, target, up))
    f = c - e
    f /= np.linalg.norm(f)
    s = np.cross(f, u)
    norm = np.linalg.norm(s)
    if norm < 1e-12:
        raise ValueError("camera up vector is parallel to the viewing direction")
    s /= norm
    u2 = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u2, -f
    m[:3, 3] = -m[:3, :3] @ e
    return _column_major(m)


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> tuple[float, ...]:
    """A perspective projection (gluPerspective); ``fov_deg`` is the vertical field of view."""
    t = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = t / aspect
    m[1, 1] = t
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return _column_major(m)


def project(
    points_world: ArrayLike, view: Sequence[float], proj: Sequence[float], width: int, height: int
) -> FloatArray:
    """Pixel coordinates (P, 2) (column, row; row 0 at the top) of world points (P, 3).

    Points behind the camera get NaN. Points outside the image get coordinates outside
    [0, width) x [0, height); drawing code clips them.
    """
    pts = np.asarray(points_world, dtype=float).reshape(-1, 3)
    homogeneous = np.column_stack([pts, np.ones(len(pts))])
    clip = homogeneous @ (_matrix(proj) @ _matrix(view)).T
    w = clip[:, 3]
    out = np.full((len(pts), 2), np.nan)
    front = w > 1e-9
    ndc = clip[front, :2] / w[front, None]
    out[front, 0] = (ndc[:, 0] + 1.0) * 0.5 * width
    out[front, 1] = (1.0 - ndc[:, 1]) * 0.5 * height
    return out


def top_camera(
    extent: tuple[float, float, float, float], width: int, height: int, fov_deg: float = TOP_FOV_DEG
) -> Camera:
    """Straight down onto ``extent`` (xmin, xmax, ymin, ymax), +x to the right, +y up the image."""
    x0, x1, y0, y1 = extent
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    half_w, half_h = max((x1 - x0) / 2.0, 0.1), max((y1 - y0) / 2.0, 0.1)
    aspect = width / height
    tan = math.tan(math.radians(fov_deg) / 2.0)
    # High enough that both half-extents fit at ground level.
    z = max(half_h / tan, half_w / (tan * aspect))
    return Camera(
        view=look_at((cx, cy, z), (cx, cy, 0.0), (0.0, 1.0, 0.0)),
        proj=perspective(fov_deg, aspect, near=0.02 * z, far=2.0 * z + 1.0),
        width=width,
        height=height,
    )


def chase_camera(
    pose: ArrayLike,
    width: int,
    height: int,
    *,
    back: float = 1.6,
    up: float = 1.1,
    ahead: float = 1.0,
    fov_deg: float = CHASE_FOV_DEG,
) -> Camera:
    """Behind and above a robot at ``pose`` (x, y, theta), looking ``ahead`` m past it."""
    x, y, th = (float(v) for v in np.asarray(pose, dtype=float)[:3])
    c, s = math.cos(th), math.sin(th)
    return Camera(
        view=look_at(
            (x - back * c, y - back * s, up), (x + ahead * c, y + ahead * s, 0.0), (0.0, 0.0, 1.0)
        ),
        proj=perspective(fov_deg, width / height, near=0.05, far=100.0),
        width=width,
        height=height,
    )
