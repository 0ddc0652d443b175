"""Overlays drawn onto rendered frames with Pillow: trails, sensor cones, ray hits, the clock.

Every overlay is geometry in world coordinates projected with the frame's own camera
(``fctl.render.camera.project``), then drawn on a transparent layer composited over the
image, so translucent cones never hide the robots under them completely. Cones and rays are
what was sensed: rays end at their logged hits (``sensed.npz``) or, without a sensed log, at
the first obstacle outline; cones are cut by the obstacles that occlude them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw

from fctl.geometry import FloatArray
from fctl.plot.occlusion import cast, visible_wedge
from fctl.plot.style import robot_rgb
from fctl.render.camera import Camera, project
from fctl.results import RunData, WorldGeometry
from fctl.results.sensed_log import Sensed

OVERLAYS = ("trails", "fov", "rays")
# Ground-level overlays float a few millimetres up so they are in front of the ground plane.
GROUND_Z = 0.005
# A trail longer than this many points is thinned: a 320-pixel image cannot show more.
MAX_TRAIL_POINTS = 400
ARC_SEGMENTS = 24
HIT_RGB = (198, 40, 40)


def _polyline(draw: ImageDraw.ImageDraw, px: FloatArray, fill: tuple[int, ...], width: int) -> None:
    # Split at NaN (points behind the camera) so no line jumps across the image.
    ok = np.isfinite(px[:, 0])
    start = None
    for i in range(len(px) + 1):
        if i < len(px) and ok[i]:
            start = i if start is None else start
            continue
        if start is not None and i - start >= 2:
            draw.line([tuple(p) for p in px[start:i]], fill=fill, width=width, joint="curve")
        start = None


def wedge_points(apex: Sequence[float], heading: float, fov: float, reach: float) -> FloatArray:
    """A sensor cone on the ground as a closed polygon (apex, then the arc), z = GROUND_Z."""
    angles = heading + np.linspace(-fov / 2.0, fov / 2.0, ARC_SEGMENTS)
    arc = np.column_stack([apex[0] + reach * np.cos(angles), apex[1] + reach * np.sin(angles)])
    ring = np.vstack([[apex[0], apex[1]], arc])
    return np.column_stack([ring, np.full(len(ring), GROUND_Z)])


def _forward(pose: FloatArray, offset: float) -> tuple[float, float]:
    return float(pose[0] + offset * math.cos(pose[2])), float(pose[1] + offset * math.sin(pose[2]))


def ray_segments(
    run: RunData, tick: int, sensed: Sensed | None, cast_k: int | None, world: WorldGeometry
) -> list[tuple[FloatArray, FloatArray, np.ndarray]]:
    """Per robot: (starts, ends, hit nothing) of its obstacle rays at ``tick``; each ray ends
    at its logged hit, or without a log at the first obstacle outline within range."""
    fan = run.obstacle_fan()
    poses = run.poses(tick)
    mounts = run.mount_offsets("obstacle")
    out = []
    for i, rid in enumerate(run.robots):
        if not np.isfinite(poses[i, 0]):
            continue
        if sensed is not None and cast_k is not None:
            starts, hits = sensed.rays(cast_k, int(rid))
            lo, hi = int(sensed.ray_offset[cast_k]), int(sensed.ray_offset[cast_k + 1])
            keep = sensed.ray_robot[lo:hi] == int(rid)
            missed = sensed.fraction[lo:hi][keep] >= 1.0
        elif fan.enabled:
            ox, oy = _forward(poses[i], float(mounts[i]))
            angles = poses[i, 2] + np.linspace(-fan.fov / 2.0, fan.fov / 2.0, max(fan.rays, 1))
            if fan.rays <= 1:
                angles = np.array([poses[i, 2]])
            starts = np.repeat([[ox, oy]], len(angles), axis=0)
            reach = cast(starts, angles, fan.range, world)
            hits = starts + reach[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
            missed = reach >= fan.range - 1e-9
        else:
            continue
        out.append((starts, hits, missed))
    return out


def _ground(points: FloatArray) -> FloatArray:
    return np.column_stack([points[:, :2], np.full(len(points), GROUND_Z)])


def draw_overlays(
    image: Image.Image,
    camera: Camera,
    run: RunData,
    tick: int,
    overlays: Sequence[str],
    sensed: Sensed | None = None,
    geometry: WorldGeometry | None = None,
) -> Image.Image:
    """``image`` (RGB) with the chosen overlays for ``tick`` composited on top; a new image.

    ``geometry`` (the world's outlines) cuts cones and unlogged rays; None cuts nothing.
    """
    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    poses = run.poses(tick)
    world = geometry if geometry is not None else WorldGeometry((), (), None)
    cast_k = sensed.cast_at(float(run.t[tick])) if sensed is not None else None

    def px(points: FloatArray) -> FloatArray:
        return project(points, camera.view, camera.proj, camera.width, camera.height)

    if "fov" in overlays:
        fov = run.neighbour_fov()
        offsets = run.mount_offsets("neighbour")
        for i, rid in enumerate(run.robots):
            if run.target[tick, i] <= 0 or not np.isfinite(poses[i, 0]):
                continue
            apex = _forward(poses[i], float(offsets[i]))
            ring = px(_ground(visible_wedge(apex, poses[i, 2], fov.fov, fov.range, world)))
            if np.all(np.isfinite(ring)):
                r, g, b = robot_rgb(int(rid))
                draw.polygon([tuple(p) for p in ring], fill=(r, g, b, 45), outline=(r, g, b, 170))

    if "trails" in overlays:
        for i, rid in enumerate(run.robots):
            xs, ys = run.x[: tick + 1, i], run.y[: tick + 1, i]
            keep = np.isfinite(xs)
            xs, ys = xs[keep], ys[keep]
            step = max(1, math.ceil(len(xs) / MAX_TRAIL_POINTS))
            pts = np.column_stack([xs[::step], ys[::step], np.full(len(xs[::step]), GROUND_Z)])
            if len(xs) and (len(xs) - 1) % step:
                pts = np.vstack([pts, [xs[-1], ys[-1], GROUND_Z]])  # end exactly at the robot
            _polyline(draw, px(pts), (*robot_rgb(int(rid)), 230), width=2)

    if "rays" in overlays:
        for starts, hits, full in ray_segments(run, tick, sensed, cast_k, world):
            a_px, b_px = px(_ground(starts)), px(_ground(hits))
            for s0, e0, missed in zip(a_px, b_px, full, strict=True):
                if not np.all(np.isfinite([*s0, *e0])):
                    continue
                draw.line([tuple(s0), tuple(e0)], fill=(90, 90, 90, 110), width=1)
                if not missed:
                    draw.ellipse([e0[0] - 2, e0[1] - 2, e0[0] + 2, e0[1] + 2], fill=(*HIT_RGB, 255))

    draw.text((4, 3), f"t = {run.t[tick]:.1f} s", fill=(0, 0, 0, 255))
    return Image.alpha_composite(image.convert("RGBA"), layer).convert("RGB")
