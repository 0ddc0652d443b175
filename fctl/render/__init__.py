"""Off-screen images of a run, rebuilt in PyBullet from its run directory.

``render_run`` rebuilds the scene from ``scene.json`` in a fresh DIRECT client, places the
robots at the logged poses of every ``stride``-th tick, takes a picture with the chosen camera
(``top``: straight down, framing the run; ``chase``: behind one robot) and draws overlays
(trails, neighbour-sensor cones cut by occluders, rays ending at their hits) projected with the camera's own matrices. Frames are
PNGs (``frame_0000.png`` ...), optionally an animated GIF and, when an encoder exists, an MP4.

The tiny software renderer is the default: it needs no GPU or display and costs about
30-40 ms per 320x240 frame (120-160 ms at 640x480, shared/perf/NOTES.md), so the default stride
keeps a render to about 60 frames, under ten seconds at the default 640x480 (320x240 was too
small to tell robots apart in a team of more than a few).

Typical use::

    render_run("runs/fig7", "runs/fig7/render", camera="chase", robot=3)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from fctl.errors import ParameterError, did_you_mean
from fctl.render.camera import Camera, chase_camera, project, top_camera
from fctl.render.encode import MP4_HINT, find_ffmpeg, write_gif, write_mp4
from fctl.render.overlay import OVERLAYS, draw_overlays
from fctl.results import load_run, run_limits, world_geometry
from fctl.results.sensed_log import read_sensed

__all__ = ["CAMERAS", "OVERLAYS", "Camera", "project", "render_run"]

log = logging.getLogger("fctl.render")

CAMERAS = ("top", "chase")
RENDERERS = ("tiny", "egl")
DEFAULT_SIZE = (640, 480)
# ~60 frames: 2-3 s of tiny-renderer time at the default size, a 6 s clip at 10 fps.
MAX_AUTO_FRAMES = 60
MAX_SIDE = 4096
# Frames are named frame_0000.png to frame_9999.png; more would also take hours to render
# (--stride 1e-9 once asked for a 44.7 GiB array of frame times).
MAX_FRAMES = 10_000


def _check(name: str, value: str, allowed: Sequence[str]) -> None:
    if value not in allowed:
        raise ParameterError(
            name,
            f"unknown {name} {value!r}; choose from {', '.join(allowed)}",
            hint=did_you_mean(value, allowed),
        )


def frame_ticks(t: np.ndarray, stride: int | None, every: float | None) -> list[int]:
    """Indices of the logged ticks to render: every ``stride`` ticks, or the first tick at or
    after each multiple of ``every`` seconds, or (neither) at most MAX_AUTO_FRAMES evenly."""
    if every is not None:
        span = float(t[-1]) - float(t[0])
        if span / every + 1 > MAX_FRAMES:
            raise ParameterError(
                "stride",
                f"{every:g} s between frames over {span:g} s of run makes more than {MAX_FRAMES} frames",
                hint=f"use a stride of at least {span / (MAX_FRAMES - 1):.3g} s",
            )
        wanted = np.arange(float(t[0]), float(t[-1]) + 1e-9, every)
        return sorted({int(i) for i in np.searchsorted(t, wanted - 1e-9) if i < t.size})
    step = stride or max(1, math.ceil(t.size / MAX_AUTO_FRAMES))
    return list(range(0, t.size, step))


def render_run(
    run_dir: str | Path,
    out_dir: str | Path,
    camera: str = "top",
    robot: int = 1,
    size: tuple[int, int] = DEFAULT_SIZE,
    stride: int | None = None,
    overlays: Sequence[str] = OVERLAYS,
    gif: bool = True,
    mp4: bool = False,
    renderer: str = "tiny",
    fps: float = 10.0,
    *,
    every: float | None = None,
) -> list[Path]:
    """Render frames of a run into ``out_dir``; returns the paths written (frames, GIF, MP4).

    ``robot`` is the id the chase camera follows. Frames are taken every ``stride`` logged
    ticks, or every ``every`` seconds of mission time (give one; default: at most 60 frames).
    ``renderer="egl"`` uses the EGL plugin when it works here and falls back to the tiny
    renderer with a logged warning. ``mp4=True`` without an encoder raises ParameterError
    before anything is rendered (an MP4 was asked for; silently writing none hid that). Frames ``frame_*.png`` left in ``out_dir`` by an earlier render are replaced.
    """
    from fctl.render.scene import RenderScene, egl_works

    _check("camera", camera, CAMERAS)
    _check("renderer", renderer, RENDERERS)
    for name in overlays:
        _check("overlay", name, OVERLAYS)
    width, height = (int(v) for v in size)
    if not (0 < width <= MAX_SIDE and 0 < height <= MAX_SIDE):
        raise ParameterError("size", f"image size must be 1..{MAX_SIDE} pixels a side, got {size}")
    if stride is not None and stride < 1:
        raise ParameterError("stride", f"must be at least 1 tick, got {stride}")
    if every is not None and not (every > 0 and math.isfinite(every)):
        raise ParameterError("stride", f"seconds between frames must be positive, got {every}")
    if stride is not None and every is not None:
        raise ParameterError("stride", "give ticks (stride) or seconds (every), not both")
    if fps <= 0:
        raise ParameterError("fps", f"must be positive, got {fps}")
    ffmpeg = find_ffmpeg() if mp4 else None
    if mp4 and ffmpeg is None:
        raise ParameterError("mp4", "no video encoder found", hint=MP4_HINT)

    run = load_run(run_dir)
    column = run.column_of(robot) if camera == "chase" else 0
    sensed = read_sensed(run.path) if {"rays", "fov"} & set(overlays) else None
    geometry = world_geometry(run.scene)
    ticks = frame_ticks(run.t, stride, every)
    use_egl = renderer == "egl" and egl_works()
    if renderer == "egl" and not use_egl:
        log.warning("the EGL renderer does not work on this machine; using the tiny renderer")

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # Stale frames from a longer earlier render would otherwise end up in the GIF or MP4.
    for old in out.glob("frame_[0-9][0-9][0-9][0-9].png"):
        old.unlink()
    written: list[Path] = []
    fixed: Camera | None = None
    if camera == "top":
        # One camera for the whole render, framing every path and obstacle of the run.
        margin = 3.0 * run.robot_radius + 0.1
        x0, x1, y0, y1 = run_limits(run, world_geometry(run.scene), margin)
        fixed = top_camera((x0, x1, y0, y1), width, height)
    with RenderScene(run, use_egl=use_egl) as scene:
        for n, k in enumerate(ticks):
            poses = run.poses(k)
            scene.set_poses(poses)
            cam = (
                fixed if fixed is not None else chase_camera(scene.last_pose(column), width, height)
            )
            image = Image.fromarray(scene.image(cam.view, cam.proj, width, height))
            if overlays:
                image = draw_overlays(image, cam, run, k, overlays, sensed, geometry)
            path = out / f"frame_{n:04d}.png"
            image.save(path)
            written.append(path)
    frames = list(written)
    if gif:
        written.append(write_gif(frames, out / "render.gif", fps))
    if ffmpeg is not None:
        written.append(write_mp4(out / "frame_%04d.png", out / "render.mp4", fps, ffmpeg))
    return written
