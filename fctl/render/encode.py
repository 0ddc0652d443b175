"""Frames to an animated GIF (Pillow, always available) or an MP4 (only with an encoder).

An MP4 needs ffmpeg: the binary bundled with ``imageio-ffmpeg`` when that package is
installed, else ``ffmpeg`` on PATH. Without either, ``find_ffmpeg`` returns None and the
caller says so; fctl never requires a video encoder.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

from PIL import Image

from fctl.errors import FctlError

MP4_HINT = "install imageio-ffmpeg (pip install imageio-ffmpeg) or put ffmpeg on PATH"


def find_ffmpeg() -> str | None:
    """The path of an ffmpeg executable, or None."""
    try:
        import imageio_ffmpeg  # type: ignore[import-not-found]

        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def write_gif(frames: Sequence[Path], path: Path, fps: float) -> Path:
    """An endlessly looping GIF of the PNG ``frames``, ``fps`` frames per second."""
    images = [Image.open(f).convert("P", palette=Image.Palette.ADAPTIVE) for f in frames]
    # GIF delays are in hundredths of a second; browsers treat < 20 ms as 100 ms.
    duration = max(int(round(1000.0 / fps)), 20)
    images[0].save(path, save_all=True, append_images=images[1:], duration=duration, loop=0)
    return path


def write_mp4(frame_pattern: Path, path: Path, fps: float, ffmpeg: str) -> Path:
    """An H.264 MP4 from ``frame_%04d.png``-style frames; raises FctlError if ffmpeg fails."""
    cmd = [
        ffmpeg,
        "-y",
        "-loglevel",
        "error",
        "-framerate",
        f"{fps:g}",
        "-i",
        str(frame_pattern),
        # yuv420p needs even sizes; the pad keeps any frame size playable everywhere.
        "-vf",
        "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        "-pix_fmt",
        "yuv420p",
        "-c:v",
        "libx264",
        str(path),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if result.returncode != 0:
        raise FctlError(f"ffmpeg failed writing {path}: {result.stderr.strip()[-500:]}")
    return path
