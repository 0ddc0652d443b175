"""Overlays drawn onto rendered frames with Pillow: trails, sensor cones, ray hits, the clock.

Every overlay is geometry in world coordinates projected with the frame's own camera
(``fctl.render.camera.project``), then drawn on a transparent layer composited over the
image, so translucent cones never hide the robots under them completely.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw

from fctl.geometry import FloatArray
from fctl.plot.runio import RayHits, Run
from fctl.plot.style import robot_rgb
from fctl.render.camera import Camera, project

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


def draw_overlays(
    image: Image.Image,
    camera: Camera,
    run: Run,
    tick: int,
    overlays: Sequence[str],
    rays: RayHits | None = None,
) -> Image.Image:
    """``image`` (RGB) with the chosen overlays for ``tick`` composited on top; a new image."""
    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    poses = run.poses(tick)

    def px(points: FloatArray) -> FloatArray:
        return project(points, camera.view, camera.proj, camera.width, camera.height)

    if "fov" in overlays:
        fov = run.neighbour_fov()
        offset = run.mount_offset("neighbour")
        for i, rid in enumerate(run.robots):
            if run.target[tick, i] <= 0 or not np.isfinite(poses[i, 0]):
                continue
            ring = px(wedge_points(_forward(poses[i], offset), poses[i, 2], fov.fov, fov.range))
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
        fan = run.obstacle_fan()
        offset = run.mount_offset("obstacle")
        if rays is not None:
            dt = float(np.median(np.diff(run.t))) if run.t.size > 1 else 1.0
            ids, hits = rays.at(float(run.t[tick]), tol=dt / 2.0)
            for rid, hit in zip(ids, hits, strict=True):
                column = run.column_of(int(rid))
                start = px(np.array([[*_forward(poses[column], offset), GROUND_Z]]))[0]
                end = px(np.array([[hit[0], hit[1], GROUND_Z]]))[0]
                if np.all(np.isfinite([*start, *end])):
                    draw.line([tuple(start), tuple(end)], fill=(*HIT_RGB, 120), width=1)
                    draw.ellipse(
                        [end[0] - 2, end[1] - 2, end[0] + 2, end[1] + 2], fill=(*HIT_RGB, 255)
                    )
        elif fan.enabled:
            # Without rays.csv only the fan and the nearest-hit distance are known.
            for i in range(run.n_robots):
                if not np.isfinite(poses[i, 0]):
                    continue
                ox, oy = _forward(poses[i], offset)
                angles = poses[i, 2] + np.linspace(-fan.fov / 2.0, fan.fov / 2.0, max(fan.rays, 1))
                for a in angles:
                    seg = px(
                        np.array(
                            [
                                [ox, oy, GROUND_Z],
                                [
                                    ox + fan.range * math.cos(a),
                                    oy + fan.range * math.sin(a),
                                    GROUND_Z,
                                ],
                            ]
                        )
                    )
                    if np.all(np.isfinite(seg)):
                        draw.line([tuple(seg[0]), tuple(seg[1])], fill=(90, 90, 90, 70), width=1)
                nearest = run.obstacle[tick, i]
                if np.isfinite(nearest) and nearest < fan.range - 1e-9:
                    ring = px(wedge_points((ox, oy), poses[i, 2], 2.0 * math.pi, nearest)[1:])
                    _polyline(draw, np.vstack([ring, ring[:1]]), (*HIT_RGB, 200), width=1)

    draw.text((4, 3), f"t = {run.t[tick]:.1f} s", fill=(0, 0, 0, 255))
    return Image.alpha_composite(image.convert("RGBA"), layer).convert("RGB")
