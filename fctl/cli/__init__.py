"""The ``fctl`` command line: parse arguments, call the public API, return an exit status.

Exit status: 0 success; 1 an expectation failed or the run failed; 2 a usage or mission error.
Errors a user can fix are printed as ``path:line:col: error: ...`` (or ``file: key: error``),
never as a Python traceback.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fctl.errors import FctlError
from fctl.run import EXIT_FAILED, EXIT_OK, EXIT_USAGE, RunOptions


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


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, help="random seed (overrides the mission's)")
    p.add_argument("--dynamics", choices=("physics", "kinematic"), help="dynamics mode")
    p.add_argument("--duration", type=float, help="mission duration in seconds")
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
    p.add_argument("--allow-large-output", action="store_true", help="run even when the expected trajectory.csv exceeds 10 GB")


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

    p = sub.add_parser("graph", help="draw a mission's automaton")
    p.add_argument("mission", type=Path)
    p.add_argument("-o", "--output", type=Path, required=True, help="FILE.dot, FILE.svg, FILE.png or FILE.pdf (required: fctl writes nowhere it is not told to; FILE.dot is written beside an image)")
    p.add_argument("--run", type=Path, help="a run directory whose traversal counts to overlay")

    p = sub.add_parser("plot", help="redraw the plots of a run directory")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=_out_path, help="where to write the figures (default: the run directory)")
    p.add_argument("--format", dest="formats", action="append", choices=("png", "svg", "pdf"))
    p.add_argument("--footprint", type=float, action="append", default=[], metavar="T", help="draw the sensor footprint at time T (repeatable)")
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
    p.add_argument("--stride", type=float, default=2.0, help="seconds between frames")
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
    p.add_argument("-o", "--output", type=Path, help="the file (default RUN_DIR/run.mcap, trajectory.parquet or run.npz)")

    p = sub.add_parser("fmt", help="rewrite missions in canonical form")
    p.add_argument("missions", type=Path, nargs="+")
    p.add_argument("--check", action="store_true", help="only report files that would change")

    p = sub.add_parser("test", help="run missions and report their expectations")
    p.add_argument("paths", type=Path, nargs="*", default=[Path("missions")])
    p.add_argument("--out", type=_out_path, default=Path("runs") / "test")
    p.add_argument("--dynamics", choices=("physics", "kinematic"))

    p = sub.add_parser("batch", help="run missions over parameter sweeps and seeds")
    p.add_argument("missions", type=Path, nargs="+", help="mission files or folders of them")
    p.add_argument("--set", dest="sweeps", action="append", default=[], type=_set_pair, metavar="NAME=V1,V2,...", help="values of a parameter to sweep (repeatable: the runs are the cartesian product)")
    p.add_argument("--seeds", help="seeds to run: N (0..N-1), A..B (inclusive) or A,B,C")
    p.add_argument("--jobs", type=int, help="runs at a time (default: the number of cores)")
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="local process pool or Ray")
    p.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--out", type=_out_path, default=Path("runs") / "batch", help="batch folder (default runs/batch)")
    p.add_argument("--retries", type=int, default=0, help="retries of a run that crashed or timed out")
    p.add_argument("--timeout", type=float, help="seconds after which a run is killed and counted failed")
    p.add_argument("--dynamics", choices=("physics", "kinematic"), help="dynamics mode of every run")
    p.add_argument("--duration", type=float, help="duration of every run in seconds")
    p.add_argument("--no-plots", action="store_true", help="no per-run or aggregate plots")
    p.add_argument("--metric", dest="metrics", action="append", metavar="NAME", help="results.csv metric the aggregate plots show (repeatable; default error_rms_window and settle_time)")
    p.add_argument("--window-after", type=float, metavar="T", help="windowed metrics (error_rms_window, error_max_window) from T seconds on (default: the second half of each run)")
    p.add_argument("--settle-tolerance", type=float, default=0.05, metavar="TOL", help="settle_time: first time from which every follower's error stays within TOL metres (default 0.05)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.add_argument("--allow-large-output", action="store_true", help="run even when a run's expected trajectory.csv exceeds 10 GB")
    return parser


def _err(message: str) -> None:
    sys.stderr.write(message.rstrip("\n") + "\n")


class _Interrupts:
    """SIGINT and SIGTERM stop the command once: the first raises ``KeyboardInterrupt``, later
    ones are ignored while the command writes what it has (a second Ctrl-C landing in the
    summary's write would lose it). SIGKILL still stops everything at once."""

    def __init__(self) -> None:
        self.seen = False
        self.previous: dict[int, Any] = {}

    def __call__(self, signum: int, frame: Any) -> None:
        if self.seen:
            return
        self.seen = True
        raise KeyboardInterrupt

    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return  # signal handlers can only be set from the main thread
        for sig in (signal.SIGINT, signal.SIGTERM):
            self.previous[sig] = signal.signal(sig, self)

    def restore(self) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)


def cmd_run(a: argparse.Namespace) -> int:
    from fctl.progress import ProgressBar
    from fctl.run import run_mission

    gui = None
    if a.gui:
        from fctl.gui import display_available
        from fctl.sim.gui import GuiView

        if not display_available():
            _err(
                "fctl run --gui: error: no display found (DISPLAY is not set); "
                "run without --gui, or use `fctl render RUN_DIR` for off-screen images"
            )
            return EXIT_USAGE
        gui = GuiView(a.speed)
    options = RunOptions(
        out_dir=a.out,
        overrides=tuple(a.overrides),
        seed=a.seed,
        dynamics=a.dynamics,
        duration=a.duration,
        plots=not a.no_plots,
        formats=tuple(a.formats or ("png",)),
        gui=gui,
        log_rays=a.log_rays,
        allow_large_output=a.allow_large_output,
    )
    bar = ProgressBar(a.mission.name, enabled=None if not a.quiet else False)
    try:
        outcome = run_mission(a.mission, options, progress=bar, announce=None if a.quiet else print)
    finally:
        bar.close()
    if outcome.message:
        _err(outcome.message)
    if outcome.status == EXIT_USAGE:
        return outcome.status
    if a.render and outcome.out_dir is not None and not outcome.interrupted:
        from fctl.render import render_run

        render_run(outcome.out_dir, outcome.out_dir / "render")
    if not a.quiet and outcome.out_dir is not None:
        from fctl.results import bounds_warnings

        for line in bounds_warnings(outcome.out_dir):
            _err(line)
        s = outcome.summary
        print(
            f"{a.mission}: {'complete' if s.get('complete') else 'INCOMPLETE'}, "
            f"{s.get('collisions', '?')} collisions, {s.get('lost_count', '?')} targets lost, "
            f"wall {s.get('wall_time', 0.0):.2f}s -> {outcome.out_dir}"
        )
        for e in s.get("expectations", []):
            print(f"  {'PASS' if e['passed'] else 'FAIL'}  expect {e['name']}  ({e['detail']})")
    return outcome.status


def cmd_check(a: argparse.Namespace) -> int:
    from fctl.dsl import check_file
    from fctl.missiontest import find_missions

    paths: list[Path] = []
    for given in a.missions:
        # A folder means every .mission file under it, as for `fctl test` and `fctl batch`;
        # a file is checked whatever its name.
        if given.is_dir():
            found = find_missions([given])
            if not found:
                _err(f"{given}: error: no .mission files in this folder")
                return EXIT_USAGE
            paths.extend(found)
        else:
            paths.append(given)
    status = EXIT_OK
    for path in paths:
        code, text = check_file(path, dict(a.overrides))
        if text:
            (sys.stdout if code == EXIT_OK else sys.stderr).write(text.rstrip("\n") + "\n")
        status = max(status, code)
    return status


def cmd_graph(a: argparse.Namespace) -> int:
    from fctl.dsl import compile_mission
    from fctl.graph import cli_graph, written_values

    compiled = compile_mission(a.mission, {})
    written = written_values(compiled.mission) if compiled.mission is not None else None
    return cli_graph(compiled.scenario.automaton, a.output, a.run, written)


def cmd_plot(a: argparse.Namespace) -> int:
    from fctl.plot import cli_plot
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
    from fctl.render import cli_render

    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        _err(f"fctl render: error: --size must be WIDTHxHEIGHT, got {a.size!r}")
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
    from fctl.view import cli_view

    return cli_view(a.run_dir, a.output, a.stride)


def cmd_export(a: argparse.Namespace) -> int:
    from fctl.export import cli_export

    return cli_export(a.run_dir, a.export_format, a.output)


def cmd_fmt(a: argparse.Namespace) -> int:
    from fctl.dsl import format_file

    status = EXIT_OK
    for path in a.missions:
        code, text = format_file(path, check=a.check)
        if text:
            # The diff of `fmt --check` is output (as for `diff`), errors go to stderr.
            if code == 1:
                print(text.rstrip("\n"))
            else:
                _err(text)
        status = max(status, code)
    return status


def cmd_test(a: argparse.Namespace) -> int:
    from fctl.missiontest import run_tests

    return run_tests(a.paths, a.out, a.dynamics)


def cmd_batch(a: argparse.Namespace) -> int:
    from fctl.batch import cli_batch

    return cli_batch(a)


COMMANDS = {
    "run": cmd_run,
    "check": cmd_check,
    "graph": cmd_graph,
    "plot": cmd_plot,
    "render": cmd_render,
    "view": cmd_view,
    "export": cmd_export,
    "fmt": cmd_fmt,
    "test": cmd_test,
    "batch": cmd_batch,
}


def main(argv: Sequence[str] | None = None, *, interrupted_early: bool = False) -> int:
    """Run the command in ``argv``; ``interrupted_early``: a signal came during start-up
    (``fctl.entry``), so stop as interrupted before doing anything."""
    interrupts = _Interrupts()
    try:
        # First of all: an interrupt during start-up must end like any other, not in a traceback.
        interrupts.install()
        if interrupted_early:
            raise KeyboardInterrupt
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except FctlError as err:
        _err(str(err))
        return EXIT_USAGE
    except KeyboardInterrupt:
        _err("fctl: interrupted")
        return EXIT_FAILED
    except BrokenPipeError:
        return EXIT_FAILED
    finally:
        interrupts.restore()


if __name__ == "__main__":
    raise SystemExit(main())
