"""The run directory: streaming writers that never leave a half-written file behind.

Every file is written under a temporary name (``.part``) and renamed into place, so a reader
sees either nothing or a complete file. ``trajectory.csv`` and ``events.jsonl`` are streamed
(memory does not grow with the mission's length); on an interrupt ``close`` still renames what
was written, whole rows only, and ``summary.json`` says ``"complete": false``.

Floats are written with ``repr``, the shortest text that reads back to the same double, so a
trajectory file is a bit-exact record of the run.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fctl.results.csv_rows import TickRows
from fctl.results.outdir import claim
from fctl.schema import KEY_COLUMNS, columns

# trajectory.csv's columns (fctl.schema: the tick's fields that are logged, in their order).
TRAJECTORY_COLUMNS = columns()
# The lateral speed (m/s, to the left) of a holonomic drive: a column after omega only in the
# runs of a team with one (every other run's file keeps the columns above, byte for byte).
LATERAL_COLUMN = "vy"


def trajectory_columns(lateral: bool = False) -> tuple[str, ...]:
    """trajectory.csv's header: ``TRAJECTORY_COLUMNS``, with ``vy`` after omega if ``lateral``."""
    return columns(optional=lateral)


# What a run directory holds besides the four data files: figures fctl plot / fctl run draw
# (every format), the GIF and the renders. A new run removes them with the data, so a rerun
# with --no-plots never leaves the previous run's figures beside its new data.
FIGURE_NAMES = ("trajectory", "errors", "modes", "footprint", "sensors")
FIGURE_FORMATS = ("png", "svg", "pdf")
DATA_FILES = ("trajectory.csv", "events.jsonl", "summary.json", "scene.json", "sensed.npz")
# The trajectory a run logs, by format (``trajectory parquet``; fctl.choices.TRAJECTORY_FORMATS);
# trajectory.parquet is also fctl export's default Parquet file, and is cleared as one.
TRAJECTORY_FILES = ("trajectory.csv", "trajectory.parquet")
DERIVED_FILES = tuple(f"{n}.{f}" for n in FIGURE_NAMES for f in FIGURE_FORMATS) + (
    "trajectory.gif",
    # fctl.plot.thumbs: the gallery thumbnails a batch draws (fctl.plot.kinds.thumbnail_name).
    "trajectory.thumb.png",
    "errors.thumb.png",
)
RENDER_FOLDER = "render"
# Made from a run's data by fctl view / fctl batch: stale beside a new run's data.
VIEW_FILES = ("view.html",)
# fctl export's default file per format (fctl.export): stale beside a new run's data too.
EXPORT_NAMES = MappingProxyType({"mcap": "run.mcap", "parquet": "trajectory.parquet", "npz": "run.npz"})

# Output-size estimate: bytes of trajectory.csv per row. Measured on the shipped missions
# (fig7_switching: 203 bytes a row, thousand_platoons: 221); the estimate rounds up.
ROW_BYTES = 240
# And per logged field of a registered sensor: a double's longest repr (24) and its comma.
SENSED_COLUMN_BYTES = 25
# And of trajectory.parquet (zstd), rounded up: fig7_switching 70 bytes a row, thousand_platoons
# 41 (bench/README.md, "Logging to Parquet"): a fifth to a third of the CSV.
PARQUET_ROW_BYTES = 80
# fctl refuses a run whose trajectory file would exceed this without --allow-large-output:
# beyond it the plots (which read the whole file) and most disks give out.
MAX_OUTPUT_BYTES = 10 * 1000**3
# fctl run warns (and suggests Parquet or a lower log rate) when the expected trajectory.csv
# passes this, by default (RunOptions.warn_output, fctl run --warn-output): a gigabyte takes
# minutes to write, read back and plot.
WARN_OUTPUT_BYTES = 1000**3


class OutputWriteError(KeyboardInterrupt):
    """Writing the run directory failed (a full disk, a file-size limit, an I/O error).

    A ``KeyboardInterrupt`` on purpose: every caller that already stops cleanly on an interrupt
    (the tick loop ends the run, keeps whole ticks, writes a summary with ``complete: false``)
    stops the same way when the disk is full, with no handling of its own.
    """

    def __init__(self, path: Path, err: OSError) -> None:
        self.reason = f"cannot write {path.name}: {err.strerror or err}"
        super().__init__(self.reason)


def estimate_rows(robots: int, duration: float, control_rate: float, log_rate: float) -> int:
    """Rows of trajectory.csv a run writes: one per robot per logged tick."""
    ticks = int(round(duration * control_rate))
    every = max(1, int(round(control_rate / log_rate)))
    return robots * (ticks // every + 1 + (1 if ticks % every else 0))


def expected_output(scenario: Any) -> tuple[int, int]:
    """(rows, bytes) of the trajectory.csv a scenario will write, estimated before the run."""
    t = scenario.timing
    rows = estimate_rows(scenario.team.size, scenario.duration, t.control_rate, t.log_rate)
    return rows, rows * (ROW_BYTES + SENSED_COLUMN_BYTES * _logged_fields(scenario))


def expected_file(scenario: Any, trajectory: str | None = None) -> tuple[str, int, int]:
    """(file name, rows, bytes) of the trajectory file a scenario will write, estimated before
    the run, in its own format or in ``trajectory`` (csv, parquet)."""
    rows, size = expected_output(scenario)
    if (trajectory or scenario.trajectory) == "parquet":
        return TRAJECTORY_FILES[1], rows, rows * (PARQUET_ROW_BYTES + SENSED_COLUMN_BYTES * _logged_fields(scenario))
    return TRAJECTORY_FILES[0], rows, size


def _logged_fields(scenario: Any) -> int:
    from fctl.registry.sensors import get_sensor

    return sum(f.logged for spec in getattr(scenario, "sensors", ()) for f in get_sensor(spec.kind).fields.values())


def human_bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError("unreachable")


def write_atomic(path: Path, text: str) -> None:
    """Write a whole file under a temporary name, then rename it into place.

    On a failed write the temporary file is removed and the old file, if any, stays as it was.
    """
    tmp = path.with_name(path.name + ".part")
    try:
        with naming(path), open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def naming(path: Path) -> Iterator[None]:
    """Re-raise an ``OSError`` that names no file (a failed write or flush: a full disk) as one
    that names ``path``, so the message says which file could not be written."""
    try:
        yield
    except OSError as err:
        if err.filename is not None:
            raise
        raise OSError(err.errno, err.strerror or str(err), str(path)) from err


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    write_atomic(
        path, json.dumps(_jsonable(data), indent=2, sort_keys=True, allow_nan=False) + "\n"
    )


# Exact types _jsonable returns as they are: looked up before the isinstance chain, whose
# Mapping test (an ABC's) was most of the cost of 9,000 events and a 10,000-robot summary.
_PLAIN = frozenset({str, int, bool, type(None)})


def _jsonable(value: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
    kind = type(value)
    if kind in _PLAIN:
        return value
    if kind is float:
        return value if math.isfinite(value) else None
    if kind is dict:
        return {str(k): _jsonable(v) for k, v in value.items()}
    if kind is list:
        return [_jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


class StreamingFile:
    """A text file streamed under ``name.part`` and renamed on ``close``.

    Each ``write`` is one whole unit (a tick's rows, an event) written with ``os.write``, so a
    failed write (a full disk) cuts nothing in half: the file is truncated back to the end of
    the last whole unit, ``OutputWriteError`` is raised, and later writes are dropped.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.tmp = path.with_name(path.name + ".part")
        self.fd: int | None = os.open(
            self.tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0), 0o644
        )
        self.size = 0  # bytes of whole units written
        self.failed: OutputWriteError | None = None

    def write(self, text: str | bytes) -> None:
        if self.fd is None or self.failed is not None:
            return
        data = text.encode("utf-8") if isinstance(text, str) else text
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(self.fd, view) :]
        except OSError as err:
            self._fail(err)
            raise self.failed from None  # type: ignore[misc]
        self.size += len(data)

    def _fail(self, err: OSError) -> None:
        self.failed = OutputWriteError(self.path, err)
        with contextlib.suppress(OSError):
            assert self.fd is not None
            os.ftruncate(self.fd, self.size)

    def close(self) -> None:
        if self.fd is None:
            return
        fd, self.fd = self.fd, None
        try:
            os.fsync(fd)
        except OSError as err:
            if self.failed is None:
                self.failed = OutputWriteError(self.path, err)
        finally:
            os.close(fd)
        os.replace(self.tmp, self.path)


# ---- trajectory rows: repr's bytes (fctl.results.csv_rows) ----------------------------------

# A trajectory row's value columns before and after its mode name (TRAJECTORY_COLUMNS' order);
# a stacked group formats its members' rows with them too (fctl.engine.tick).
_FLOATS = tuple(c for c in TRAJECTORY_COLUMNS if c not in KEY_COLUMNS)
BEFORE_MODE = _FLOATS[: _FLOATS.index("mode")]
AFTER_MODE = _FLOATS[_FLOATS.index("mode") + 1 :]

class RunWriter:
    """Writes trajectory rows, events and the final files of one run into ``out_dir``."""

    def __init__(
        self,
        out_dir: Path,
        mode_names: Sequence[str],
        targets: Sequence[int],
        sensed: Sequence[str] = (),
        lateral: bool = False,
        trajectory: str = "csv",
    ) -> None:
        """``sensed``: the registered sensors' logged fields (``gps.x``), columns after the
        contract's; ``lateral``: the team has a holonomic drive, and the rows a ``vy`` column;
        ``trajectory``: the rows' file, ``csv`` (trajectory.csv) or ``parquet``
        (trajectory.parquet, ``fctl.results.parquet``)."""
        if trajectory == "parquet":
            from fctl.results.parquet import require_pyarrow

            require_pyarrow()  # before the folder is cleared: a refused run changes nothing
        self.out_dir = out_dir
        self.format = trajectory
        self.before = (*BEFORE_MODE, LATERAL_COLUMN) if lateral else BEFORE_MODE
        self.after = AFTER_MODE + tuple(sensed)
        self.columns = trajectory_columns(lateral) + tuple(sensed)
        # Held from before the folder is cleared until the summary is written: whoever writes a
        # run directory (the CLI, fctl.simulate, a Simulation) is refused while another holds it,
        # instead of deleting the other run's .part files.
        self._lock = contextlib.ExitStack()
        self._lock.enter_context(claim(out_dir, "out_dir", sole=True))
        try:
            self._open(out_dir, mode_names, targets)
        except BaseException:
            self._lock.close()
            raise

    def _open(self, out_dir: Path, mode_names: Sequence[str], targets: Sequence[int]) -> None:
        # A new run replaces the outputs of an earlier one in the same folder: left in place, an
        # old complete summary would sit beside the new run's partial files if this one died.
        clear_outputs(out_dir)
        self.modes = list(mode_names)
        self.ids = np.arange(1, len(targets) + 1)
        self.target_ids = np.array([t + 1 if t >= 0 else 0 for t in targets])
        # The constant columns, formatted once: "robot,target" per robot.
        self.head_texts = [f"{i},{g}" for i, g in zip(self.ids.tolist(), self.target_ids.tolist(), strict=True)]
        self.tick_rows = TickRows(self.head_texts, self.modes, self.before, self.after)
        self.trajectory: Any
        if self.format == "parquet":
            from fctl.results.parquet import ParquetTrajectory

            self.trajectory = ParquetTrajectory(out_dir / TRAJECTORY_FILES[1], self.columns, self.modes, self.ids, self.target_ids)
        else:
            self.trajectory = StreamingFile(out_dir / TRAJECTORY_FILES[0])
            self.trajectory.write(",".join(self.columns) + "\n")
        self.events = StreamingFile(out_dir / "events.jsonl")

    def rows(self, t: float, cols: Mapping[str, np.ndarray], mode: np.ndarray) -> None:
        """One row per robot; ``cols`` holds every numeric column but t, robot, target, mode.

        The bytes are those of ``repr`` per value (``fctl.results.csv_rows``), and the tick goes to
        the file in one write, so a failed write keeps whole ticks only. A Parquet trajectory
        takes the arrays as they are.
        """
        if self.format == "parquet":
            self.trajectory.rows(t, cols, mode)
            return
        self.trajectory.write(self.tick_rows.format(float(t), cols, mode)[0])

    def event(self, record: Mapping[str, Any]) -> None:
        self.events.write(json.dumps(_jsonable(record), sort_keys=True, allow_nan=False) + "\n")

    def close(self) -> None:
        """Close the files (a run that ended without a summary) and release the folder."""
        with self._lock:
            self._close_files()

    def _close_files(self) -> None:
        try:
            self.trajectory.close()
        finally:
            self.events.close()

    @property
    def failure(self) -> str | None:
        """Why writing stopped early (a full disk), or None."""
        for f in (self.trajectory, self.events):
            if f.failed is not None:
                return f.failed.reason
        return None

    def finish(self, summary: Mapping[str, Any], scene: Mapping[str, Any]) -> None:
        with self._lock:
            self._close_files()
            failure = self.failure
            if failure is not None:
                # The loop stopped as on an interrupt; the summary says why, and is not complete.
                summary = {**summary, "complete": False, "stopped": failure}
            write_json(self.out_dir / "scene.json", scene)
            write_json(self.out_dir / "summary.json", summary)


def clear_figures(out_dir: Path) -> None:
    """Remove the figures a run's drawing may have written (fctl run, fctl plot)."""
    for name in DERIVED_FILES:
        path = out_dir / name
        if path.is_symlink() or path.is_file():
            path.unlink()


def clear_outputs(out_dir: Path) -> None:
    """Remove what an earlier run left in ``out_dir``: data, figures, renders, exports at
    their default names, ``.part`` files."""
    names = DATA_FILES + DERIVED_FILES + VIEW_FILES + tuple(EXPORT_NAMES.values())
    for name in names + tuple(n + ".part" for n in names):
        path = out_dir / name
        if path.is_symlink() or path.is_file():
            path.unlink()
    # Only the files a render writes: a folder called "render" may hold a user's own files.
    render = out_dir / RENDER_FOLDER
    if render.is_dir() and not render.is_symlink():
        for path in (
            *render.glob("frame_[0-9][0-9][0-9][0-9].png"),
            render / "render.gif",
            render / "render.mp4",
        ):
            if path.is_file():
                path.unlink()
