"""``fctl plot``, ``render``, ``view``, ``export``: files drawn from a run directory.

Each prints the paths it wrote and exits 0, or prints the error and exits 2; the library
functions behind them (``fctl.plot.draw_run``, ``fctl.render.render_run``,
``fctl.view.write_view``, ``fctl.export.export_run``) return the paths and raise.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from fctl.cli.status import EXIT_USAGE, err, write_paths
from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE


def cmd_plot(a: argparse.Namespace) -> int:
    from fctl.plot.style import DEFAULT_DPI, DEFAULT_SIZE

    return cli_plot(
        a.run_dir,
        tuple(a.formats or ("png",)),
        a.out,
        tuple(a.footprint),
        a.gif,
        size=a.size or DEFAULT_SIZE,
        dpi=a.dpi if a.dpi is not None else DEFAULT_DPI,
        title=a.title,
        legend=a.legend,
    )


def cmd_render(a: argparse.Namespace) -> int:
    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        err(f"fctl render: error: --size must be WIDTHxHEIGHT, got {a.size!r}")
        return EXIT_USAGE
    return cli_render(
        a.run_dir,
        out_dir=a.out,
        camera=a.camera,
        robot=a.robot,
        size=(w, h),
        stride=a.stride,
        overlays=tuple(a.overlay or ("trails",)),
        renderer=a.renderer,
        mp4=a.mp4,
    )


def cmd_view(a: argparse.Namespace) -> int:
    return cli_view(a.run_dir, a.output, a.stride)


def cmd_export(a: argparse.Namespace) -> int:
    return cli_export(a.run_dir, a.export_format, a.output, force=a.force)


def cli_plot(
    run_dir: str | Path,
    formats: Sequence[str] = ("png",),
    out: str | Path | None = None,
    footprint_times: Sequence[float] = (),
    gif: bool = False,
    *,
    size: tuple[float, float] = DEFAULT_SIZE,
    dpi: float = DEFAULT_DPI,
    title: str | None = None,
    legend: str = "outside",
) -> int:
    """Draw a run's figures (and ``trajectory.gif``), printing each path written.

    Returns 0, or 2 with the error on stderr when the run directory or an option is bad.
    """

    def make() -> list[Path]:
        from fctl.plot.animate import animate_run
        from fctl.plot.draw import draw_run

        written = draw_run(
            run_dir,
            out,
            formats,
            size,
            dpi,
            footprint_times=footprint_times,
            title=title,
            legend=legend,
        )
        paths = [p for group in written.values() for p in group]
        if gif:
            target = (Path(out) if out is not None else Path(run_dir)) / "trajectory.gif"
            paths.append(animate_run(run_dir, target))
        return paths

    return write_paths(make)


def cli_render(
    run_dir: str | Path,
    out_dir: str | Path | None = None,
    camera: str = "top",
    robot: int = 1,
    size: tuple[int, int] | None = None,
    stride: float | None = None,
    overlays: Sequence[str] | None = None,
    gif: bool = True,
    mp4: bool = False,
    renderer: str = "tiny",
    fps: float = 10.0,
) -> int:
    """Frames into ``out_dir`` (default ``<run_dir>/render``); prints how many, and the other
    files written.

    ``stride`` here is in seconds of mission time between frames (the CLI's ``--stride``);
    None renders at most 60 frames evenly; ``size`` and ``overlays`` default to
    ``fctl.render``'s. Returns 0, or 2 with the error on stderr.
    Warnings (EGL fallback, no MP4 encoder) are logged on ``fctl.render``; with logging
    unconfigured Python prints them to stderr.
    """
    from fctl.render import DEFAULT_SIZE, OVERLAYS, render_run

    target = Path(out_dir) if out_dir is not None else Path(run_dir) / "render"

    def make() -> list[Path]:
        return render_run(
            run_dir,
            target,
            camera,
            robot,
            size or DEFAULT_SIZE,
            None,
            OVERLAYS if overlays is None else overlays,
            gif,
            mp4,
            renderer,
            fps,
            every=stride,
        )

    def show(written: list[Path]) -> None:
        frames = [p for p in written if p.name.startswith("frame_")]
        print(f"{len(frames)} frames in {target}")
        for p in written:
            if p not in frames:
                print(p)

    return write_paths(make, show)


def cli_view(run_dir: str | Path, out: str | Path | None = None, stride: int = 1) -> int:
    """Write view.html and print its path; 0, or 2 with the error on stderr."""
    from fctl.view import write_view

    return write_paths(lambda: [write_view(run_dir, out, stride)])


def cli_export(run_dir: str | Path, fmt: str, out: str | Path | None = None, *, force: bool = False) -> int:
    """Export the run and print the path written; 0, or 2 with the error on stderr (a damaged
    run folder, or an ``out`` that is a folder, exists without ``force`` or is a run's file)."""
    from fctl.export import export_run
    from fctl.results.sensed_log import FILE_NAME

    def show(written: list[Path]) -> None:
        for p in written:
            print(p)
        if fmt == "mcap" and not (Path(run_dir) / FILE_NAME).exists():
            err(f"note: no /scan topic: the run has no {FILE_NAME} (run it with --log-rays to log its rays)")

    return write_paths(lambda: [export_run(run_dir, fmt, out, force=force)], show)
