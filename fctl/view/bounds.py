"""The part of the plane ``view.html`` shows: every pose and every sensor fan of the whole run.

Any robot can be picked in the page, and the picked robot's fans are drawn, so the bounds hold
each robot's neighbour wedge and obstacle fan at every logged tick, as well as the obstacles
(``fctl.results.run_limits``). A fan is a circular sector from its mount point; its extent along
a direction is found per pose in closed form, vectorised over ticks x robots.

Typical use::

    x0, x1, y0, y1 = view_limits(load_run("runs/fig7"))
"""

from __future__ import annotations

import math

import numpy as np

from fctl.results import RunData, run_limits, world_geometry
from fctl.results.files import FloatArray

Limits = tuple[float, float, float, float]


def _reach(theta: FloatArray, half: float, direction: float) -> FloatArray:
    """Per pose, the largest cos(a - direction) over the sector a in theta +- half, apex included.

    When the direction lies inside the sector that is 1; otherwise the nearest edge decides.
    The apex (the mount point, 0) keeps a narrow fan pointing away from being counted negative.
    """
    off = np.abs((theta - direction + math.pi) % (2 * math.pi) - math.pi)
    return np.maximum(np.where(off <= half, 1.0, np.cos(off - half)), 0.0)


def fan_extent(
    x: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    mount: float | FloatArray,
    reach: float,
    fov: float,
) -> Limits | None:
    """(xmin, xmax, ymin, ymax) of a sector fan of radius ``reach`` and width ``fov`` (rad) seen
    from ``mount`` m ahead of each finite pose; None when there is no pose or no reach.

    ``x``, ``y``, ``theta`` are (T, N); ``mount`` is one offset or one per robot (N,).
    """
    mounts = np.broadcast_to(np.asarray(mount, dtype=float), x.shape)
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(theta)
    if reach <= 0 or not ok.any():
        return None
    th = theta[ok]
    mx = x[ok] + mounts[ok] * np.cos(th)
    my = y[ok] + mounts[ok] * np.sin(th)
    half = min(max(fov, 0.0), 2 * math.pi) / 2
    return (
        float(np.min(mx - reach * _reach(th, half, math.pi))),
        float(np.max(mx + reach * _reach(th, half, 0.0))),
        float(np.min(my - reach * _reach(th, half, -math.pi / 2))),
        float(np.max(my + reach * _reach(th, half, math.pi / 2))),
    )


def _mounts(run: RunData, sensor: str) -> float | FloatArray:
    return run.mount_offsets(sensor) if run.mixed_team else run.mount_offset(sensor)


def view_limits(run: RunData) -> Limits:
    """(xmin, xmax, ymin, ymax) of the page's view: obstacles, poses and fans, plus a pad."""
    # The pad leaves room around the outermost shape for a robot's triangle, the picked
    # robot's ring and its label, so nothing is drawn on the page's edge.
    pad = 3.0 * run.robot_radius + 0.2
    x0, x1, y0, y1 = run_limits(run, world_geometry(run.scene), margin=pad)
    nb = run.neighbour_fov()
    ob = run.obstacle_fan()
    fans = [fan_extent(run.x, run.y, run.theta, _mounts(run, "neighbour"), nb.range, nb.fov)]
    if ob.enabled and ob.rays > 0:
        # One ray points straight ahead, whatever the fan's width (as view.js draws it).
        fov = ob.fov if ob.rays > 1 else 0.0
        fans.append(fan_extent(run.x, run.y, run.theta, _mounts(run, "obstacle"), ob.range, fov))
    for fan in fans:
        if fan is not None:
            x0, x1 = min(x0, fan[0] - pad), max(x1, fan[1] + pad)
            y0, y1 = min(y0, fan[2] - pad), max(y1, fan[3] + pad)
    return x0, x1, y0, y1
