"""The ``fctl`` argument parser: every command, option and help text."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from fctl.choices import DYNAMICS, SIMULATORS, TRAJECTORY_FORMATS
from fctl.cli.status import EXIT_USAGE
from fctl.plot.kinds import PLOT_MODES
from fctl.results.record import WARN_OUTPUT_BYTES
from fctl.seeds import seed_argument


class _Parser(argparse.ArgumentParser):
    """argparse that exits with status 2 and a one-line message (its own convention too)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"fctl: error: {message}\n")
        raise SystemExit(EXIT_USAGE)


def _set_pair(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def _inches(text: str) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in inches, got {text!r}") from None
    if not (w > 0 and h > 0):
        raise argparse.ArgumentTypeError(f"width and height must be positive, got {text!r}")
    return w, h


def _measure(dim: str) -> Callable[[str], float]:
    """An option's type that reads a number as a mission writes it, unit and all (``300s``,
    ``5min``, ``5cm``), in SI: the command line takes what ``--set`` and the mission take."""

    def parse(text: str) -> float:
        from fctl.dsl.units import UnitError, si_from_text

        try:
            return si_from_text(text, dim)
        except UnitError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    parse.__name__ = dim  # argparse names the type in its own messages
    return parse


# The units of --warn-output, as fctl.results.record.human_bytes writes sizes (powers of 1000).
_BYTE_UNITS = {"": 1, "b": 1, "kb": 1e3, "mb": 1e6, "gb": 1e9, "tb": 1e12}


def _size(text: str) -> float | None:
    """A file size as ``500MB``, ``1.5GB`` or a number of bytes; ``off``: None (no warning)."""
    if text.strip().lower() == "off":
        return None
    number = text.strip().rstrip("kKmMgGtTbB ")
    unit = text.strip()[len(number) :].strip().lower()
    try:
        value = float(number) * _BYTE_UNITS[unit]
    except (ValueError, KeyError):
        raise argparse.ArgumentTypeError(f"expected a size such as 500MB or 2GB (or off), got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a size from 0 bytes, got {text!r}")
    return value


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    import fctl

    try:
        return version("fctl")
    except PackageNotFoundError:
        return fctl.__version__
def _out_path(text: str) -> Path:
    # Path("") is Path("."): an empty --out would silently mean the working directory.
    if not text.strip():
        raise argparse.ArgumentTypeError("empty path (name a folder; '.' means this one)")
    return Path(text)


def _add_user_code_option(p: argparse.ArgumentParser) -> None:
    # The static commands only: run, test and batch exist to run the mission, code and all.
    p.add_argument(
        "--no-user-code",
        action="store_true",
        help="refuse to run the Python a mission's `use` names (also FCTL_NO_USER_CODE=1): "
        "an error at the `use` line instead",
    )


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=seed_argument, help="random seed, 0 to 2^32 - 1 (overrides the mission's)")
    p.add_argument("--integration", "--dynamics", dest="dynamics", choices=DYNAMICS, help="integration mode: PyBullet multibody or each drive's exact kinematic step (--dynamics: the same)")
    p.add_argument("--duration", type=_measure("time"), metavar="T", help="mission duration (300, 300s, 5min: a bare number is in seconds)")
    p.add_argument("--simulator", choices=SIMULATORS, help="what simulates the world: PyBullet (the default) or the native 2-D world (kinematic runs only); overrides the mission's")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        type=_set_pair,
        metavar="NAME=VALUE",
        help="override every parameter NAME (or SECTION.NAME) of the mission",
    )
    p.add_argument("--no-plots", action="store_true", help="do not draw plots after the run")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.add_argument("--allow-large-output", action="store_true", help="run even when the expected trajectory file exceeds 10 GB")
    p.add_argument("--trajectory", choices=TRAJECTORY_FORMATS, help="the file the rows are logged to: trajectory.csv (the default) or a streamed trajectory.parquet (the export extra); overrides the mission's")
    p.add_argument("--warn-output", type=_size, default=WARN_OUTPUT_BYTES, metavar="SIZE", help="warn before the run when the expected trajectory.csv passes SIZE (default 1GB; off: never), suggesting Parquet or a lower log rate")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fctl", description="Multi-robot formation-control simulator.")
    parser.add_argument("--version", action="version", version=f"fctl {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("run", help="run a mission")
    p.add_argument("mission", type=Path)
    p.add_argument("--out", type=_out_path, help="output directory (default runs/<mission name>/)")
    _add_run_options(p)
    p.add_argument("--format", dest="formats", action="append", choices=("png", "svg", "pdf"), help="plot formats (repeatable; default png)")
    p.add_argument("--render", action="store_true", help="also render off-screen frames and a GIF")
    p.add_argument("--gui", action="store_true", help="watch the run in PyBullet's GUI (needs a display)")
    p.add_argument("--log-rays", action="store_true", help="also write sensed.npz: every ray's hit and line-of-sight result, drawn by plot --footprint and render")
    p.add_argument("--speed", type=float, default=1.0, help="GUI pacing: 1 = real time")

    p = sub.add_parser("check", help="parse, compile and statically check missions")
    p.add_argument("missions", type=Path, nargs="+", help="mission files or folders of them")
    p.add_argument("--set", dest="overrides", action="append", default=[], type=_set_pair, metavar="NAME=VALUE")
    _add_user_code_option(p)

    p = sub.add_parser("graph", help="draw a mission's automaton")
    p.add_argument("mission", type=Path)
    p.add_argument("-o", "--output", type=Path, required=True, help="FILE.dot, FILE.svg, FILE.png or FILE.pdf (required: fctl writes nowhere it is not told to; FILE.dot is written beside an image)")
    p.add_argument("--run", type=Path, help="a run directory whose traversal counts to overlay")
    _add_user_code_option(p)

    p = sub.add_parser("theory", help="what the formation families' theory predicts for a mission's links")
    p.add_argument("mission", type=Path, help="a mission with links")
    p.add_argument("--k", type=float, help="the gain, for every family law (default: the mission's)")
    _add_user_code_option(p)

    p = sub.add_parser("plot", help="redraw the plots of a run directory")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=_out_path, help="where to write the figures (default: the run directory)")
    p.add_argument("--format", dest="formats", action="append", choices=("png", "svg", "pdf"))
    p.add_argument("--footprint", type=_measure("time"), action="append", default=[], metavar="T", help="draw the sensor footprint at time T (repeatable; 12 or 12s)")
    p.add_argument("--gif", action="store_true", help="also write an animated GIF of the 2D plot")
    p.add_argument("--size", type=_inches, default=None, metavar="WxH", help="figure size in inches (default 6.4x4.8)")
    p.add_argument("--dpi", type=float, default=None, help="resolution of PNGs (default 150)")
    p.add_argument("--title", default=None, help="title of every figure (\"\" for none; default: each figure's own)")
    p.add_argument("--legend", choices=("outside", "inside", "none"), default="outside", help="legend beside the axes (default), inside them, or none")

    p = sub.add_parser("render", help="render off-screen frames of a run")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=_out_path)
    p.add_argument("--camera", choices=("top", "chase"), default="top")
    p.add_argument("--robot", type=int, default=1, help="robot the chase camera follows")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels (default 640x480)")
    p.add_argument("--stride", type=_measure("time"), default=2.0, help="time between frames (default 2s; a bare number is in seconds)")
    p.add_argument("--overlay", action="append", choices=("trails", "fov", "rays"), help="overlays (repeatable)")
    p.add_argument("--renderer", choices=("tiny", "egl"), default="tiny")
    p.add_argument("--mp4", action="store_true", help="also an MP4 (needs the video extra or ffmpeg on PATH; exit 2 without)")

    p = sub.add_parser("view", help="write a self-contained view.html to watch a run in a browser")
    p.add_argument("run_dir", type=Path)
    p.add_argument("-o", "--output", type=Path, help="the page's path (default RUN_DIR/view.html)")
    p.add_argument("--stride", type=int, default=1, help="keep every N-th logged tick (smaller pages for long runs)")

    p = sub.add_parser("export", help="write a run as MCAP (Foxglove), Parquet or NumPy npz")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--format", dest="export_format", required=True, choices=("mcap", "parquet", "npz"))
    p.add_argument("-o", "--output", type=_out_path, help="the file to write, not a folder (default RUN_DIR/run.mcap, trajectory.parquet or run.npz)")
    p.add_argument("--force", action="store_true", help="replace an existing file (never one of the run's own files)")

    p = sub.add_parser("fmt", help="rewrite missions in canonical form")
    p.add_argument("missions", type=Path, nargs="+")
    p.add_argument("--check", action="store_true", help="only report files that would change")
    _add_user_code_option(p)

    p = sub.add_parser("test", help="run missions and report their expectations")
    p.add_argument("paths", type=Path, nargs="*", default=[Path("missions")])
    p.add_argument("--out", type=_out_path, default=Path("runs") / "test")
    p.add_argument("--integration", "--dynamics", dest="dynamics", choices=DYNAMICS)
    p.add_argument("--simulator", choices=SIMULATORS, help="what simulates every mission's world (see fctl run --simulator)")
    p.add_argument("--trajectory", choices=TRAJECTORY_FORMATS, help="the file every mission logs its rows to (see fctl run --trajectory)")

    p = sub.add_parser("batch", help="run missions over parameter sweeps and seeds")
    p.add_argument("missions", type=Path, nargs="+", help="mission files or folders of them")
    p.add_argument("--set", dest="sweeps", action="append", default=[], type=_set_pair, metavar="NAME=V1,V2,...", help="values of a parameter to sweep (repeatable: the runs are the cartesian product)")
    p.add_argument("--seeds", help="seeds to run: N (0..N-1), A..B (inclusive) or A,B,C")
    p.add_argument("--jobs", type=int, help="runs at a time (default: the number of cores)")
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="local process pool or Ray")
    p.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--out", type=_out_path, default=Path("runs") / "batch", help="batch folder (default runs/batch)")
    p.add_argument("--retries", type=int, default=0, help="retries of a run that crashed or timed out (a retry runs alone)")
    p.add_argument("--timeout", type=_measure("time"), metavar="T", help="time after which a run is killed and counted failed (a group of k runs: k times it; 600, 600s, 10min)")
    p.add_argument(
        "--group",
        type=int,
        default=32,
        metavar="N",
        help="at most N runs of one mission share a process, stepped together with byte-identical outputs "
        "(default 32; 1: a process per run); results.csv's group and group_size columns show the groups",
    )
    p.add_argument("--integration", "--dynamics", dest="dynamics", choices=DYNAMICS, help="integration mode of every run (--dynamics: the same)")
    p.add_argument("--duration", type=_measure("time"), metavar="T", help="duration of every run (300, 300s, 5min: a bare number is in seconds)")
    p.add_argument("--plots", choices=PLOT_MODES, help="per-run figures: thumbs (default: the gallery's trajectory and error thumbnails, full-size figures deferred to fctl plot RUN_FOLDER), full (every figure at full size, as fctl run draws them), none (no per-run or aggregate plots)")
    p.add_argument("--no-plots", action="store_true", help="no per-run or aggregate plots (--plots none)")
    p.add_argument("--metric", dest="metrics", action="append", metavar="NAME", help="results.csv metric the aggregate plots show (repeatable; default error_rms_window and settle_time)")
    p.add_argument("--window-after", type=_measure("time"), metavar="T", help="windowed metrics (error_rms_window, error_max_window) from time T on (30 or 30s; default: the second half of each run)")
    p.add_argument("--settle-tolerance", type=_measure("length"), default=0.05, metavar="TOL", help="settle_time: first time from which every follower's error stays within TOL (0.05, 5cm; default 0.05 m)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.add_argument("--allow-large-output", action="store_true", help="run even when a run's expected trajectory.csv exceeds 10 GB")

    p = sub.add_parser("twins", help="build the compiled twins ahead of time (numba), so every run starts them without numba")
    p.add_argument("action", choices=("build", "status"), help="build: compile them for this source and machine (it prints how long it took; needs a C compiler); status: whether they are built")
    p.add_argument("--force", action="store_true", help="build again even where a build is there")
    return parser
