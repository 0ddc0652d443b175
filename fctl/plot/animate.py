"""An animated GIF of the 2D trajectory plot, written frame by frame with Pillow.

The static parts (obstacles, the whole paths faintly, axes, legend) are rendered once; each
frame restores that background, draws only the trails, the robot shapes and the clock over it
(blitting), and copies the Agg buffer into a Pillow image. No ffmpeg or ImageMagick is needed.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.patches import Patch
from PIL import Image

from fctl.errors import ParameterError
from fctl.plot.artists import (
    draw_bounds,
    draw_obstacles,
    draw_robots,
    footprint,
    frame_equal,
    robot_rings,
    robot_triangles,
)
from fctl.plot.figure import house_style, new_figure
from fctl.plot.style import hex_to_rgb, mode_colours, robot_colour, robot_label
from fctl.results import RunData, load_run, run_limits, world_geometry

# Enough frames for smooth motion, few enough that a long run animates in seconds and the
# GIF stays a few MB.
MAX_AUTO_FRAMES = 150


def default_stride(ticks: int, max_frames: int = MAX_AUTO_FRAMES) -> int:
    """The tick stride giving at most ``max_frames`` frames."""
    return max(1, math.ceil(ticks / max_frames))


def animate_run(
    run_dir: str | Path,
    path: str | Path,
    fps: float = 10.0,
    stride: int | None = None,
    *,
    size: tuple[float, float] = (5.0, 4.0),
    dpi: float = 100.0,
    run: RunData | None = None,
) -> Path:
    """Write an animated GIF of the run's trajectories to ``path``; returns the path.

    ``stride``: ticks between frames (default: at most 150 frames). Robots are filled with the
    colour of their current mode and outlined in their own colour.
    """
    if fps <= 0:
        raise ParameterError("fps", f"must be positive, got {fps}")
    if stride is not None and stride < 1:
        raise ParameterError("stride", f"must be at least 1, got {stride}")
    run = run if run is not None else load_run(run_dir)
    out = Path(path)
    ticks = list(range(0, run.t.size, stride or default_stride(run.t.size)))
    if ticks[-1] != run.t.size - 1:
        ticks.append(run.t.size - 1)

    with house_style():
        fig = new_figure(size, dpi)
        ax = fig.add_subplot()
        geometry = world_geometry(run.scene)
        draw_obstacles(ax, geometry)
        draw_bounds(ax, geometry)
        trails = []
        for i, rid in enumerate(run.robots):
            colour = robot_colour(int(rid))
            ax.plot(run.x[:, i], run.y[:, i], color=colour, alpha=0.15, linewidth=0.8)
            (trail,) = ax.plot([], [], color=colour, label=robot_label(int(rid)))
            trails.append(trail)
        x0, x1, y0, y1 = run_limits(run, geometry, margin=3.0 * run.robot_radius)
        frame_equal(ax, x0, x1, y0, y1)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        colours = mode_colours(run.mode_names)
        used = [run.mode_names[c] for c in np.unique(run.mode[run.mode >= 0])]
        handles = [*trails, *(Patch(facecolor=colours[m], label=m) for m in used)]
        ax.legend(handles=handles, loc="upper right", fontsize=7)
        clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top")
        radius = footprint(run)
        tris, rings = draw_robots(ax, run.poses(0), list(run.robots), radius)
        moving = [*trails, tris, rings, clock]
        for artist in moving:
            artist.set_animated(True)
        # Blitting: the static scene is rendered once and restored under each frame's moving
        # artists, several times faster than redrawing the whole figure per frame.
        canvas = fig.canvas
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]

        frames: list[Image.Image] = []
        for k in ticks:
            for i, trail in enumerate(trails):
                trail.set_data(run.x[: k + 1, i], run.y[: k + 1, i])
            poses = run.poses(k)
            ok = np.all(np.isfinite(poses), axis=1)
            ids = run.robots[ok]
            own = radius[ok] if isinstance(radius, np.ndarray) else radius
            tris.set_verts(list(robot_triangles(poses[ok], own)))
            tris.set_facecolor(
                [colours[run.mode_names[c]] if c >= 0 else "white" for c in run.mode[k, ok]]
            )
            rings.set_verts(list(robot_rings(poses[ok], own)))
            rings.set_edgecolor([robot_colour(int(r)) for r in ids])
            clock.set_text(f"t = {run.t[k]:.1f} s")
            canvas.restore_region(background)  # type: ignore[attr-defined]
            for artist in moving:
                ax.draw_artist(artist)
            rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
            frames.append(Image.fromarray(rgba[..., :3].copy()))
    swatch = [*(colours[m] for m in used), *(robot_colour(int(r)) for r in run.robots)]
    palette = shared_palette(frames[0], frames[-1], swatch)
    out.parent.mkdir(parents=True, exist_ok=True)
    indexed = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    indexed[0].save(
        out,
        save_all=True,
        append_images=indexed[1:],
        duration=max(int(round(1000.0 / fps)), 20),
        loop=0,
    )
    return out


def shared_palette(first: Image.Image, last: Image.Image, colours: list[str]) -> Image.Image:
    """One 256-colour palette for every frame, from the first and last frames and a swatch.

    Quantising each frame on its own costs ~15 ms a frame and makes colours flicker between
    frames; mapping every frame onto one palette is ~50x cheaper. The swatch holds every mode
    and robot colour, so a mode first entered mid-run keeps its exact colour.
    """
    w, h = first.size
    sheet = Image.new("RGB", (w, 2 * h + 8), "white")
    sheet.paste(first, (0, 0))
    sheet.paste(last, (0, h))
    for i, colour in enumerate(colours):
        sheet.paste(hex_to_rgb(colour), (8 * i % w, 2 * h, 8 * i % w + 8, 2 * h + 8))
    return sheet.quantize(colors=256, method=Image.Quantize.FASTOCTREE)
