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
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

TRAJECTORY_COLUMNS = (
    "t",
    "robot",
    "target",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "mode",
    "d",
    "beta",
    "gamma",
    "d_meas",
    "beta_meas",
    "lost",
    "d0",
    "beta0",
    "obstacle",
)


# What a run directory holds besides the four data files: figures fctl plot / fctl run draw
# (every format), the GIF and the renders. A new run removes them with the data, so a rerun
# with --no-plots never leaves the previous run's figures beside its new data.
FIGURE_NAMES = ("trajectory", "errors", "modes", "footprint")
FIGURE_FORMATS = ("png", "svg", "pdf")
DATA_FILES = ("trajectory.csv", "events.jsonl", "summary.json", "scene.json", "sensed.npz")
DERIVED_FILES = tuple(f"{n}.{f}" for n in FIGURE_NAMES for f in FIGURE_FORMATS) + ("trajectory.gif",)
RENDER_FOLDER = "render"
# Made from a run's data by fctl view / fctl batch: stale beside a new run's data.
VIEW_FILES = ("view.html",)

# Output-size estimate: bytes of trajectory.csv per row. Measured on the shipped missions
# (fig7_switching: 203 bytes a row, thousand_platoons: 221); the estimate rounds up.
ROW_BYTES = 240
# fctl refuses a run whose trajectory.csv would exceed this without --allow-large-output:
# beyond it the plots (which read the whole file) and most disks give out.
MAX_OUTPUT_BYTES = 10 * 1000**3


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
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    write_atomic(path, json.dumps(_jsonable(data), indent=2, sort_keys=True, allow_nan=False) + "\n")


def _jsonable(value: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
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
        self.fd: int | None = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0), 0o644)
        self.size = 0  # bytes of whole units written
        self.failed: OutputWriteError | None = None

    def write(self, text: str) -> None:
        if self.fd is None or self.failed is not None:
            return
        data = text.encode("utf-8")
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


class RunWriter:
    """Writes trajectory rows, events and the final files of one run into ``out_dir``."""

    def __init__(self, out_dir: Path, mode_names: Sequence[str], targets: Sequence[int]) -> None:
        self.out_dir = out_dir
        out_dir.mkdir(parents=True, exist_ok=True)
        # A new run replaces the outputs of an earlier one in the same folder: left in place, an
        # old complete summary would sit beside the new run's partial files if this one died.
        clear_outputs(out_dir)
        self.modes = list(mode_names)
        self.ids = np.arange(1, len(targets) + 1)
        self.target_ids = np.array([t + 1 if t >= 0 else 0 for t in targets])
        self.trajectory = StreamingFile(out_dir / "trajectory.csv")
        self.trajectory.write(",".join(TRAJECTORY_COLUMNS) + "\n")
        self.events = StreamingFile(out_dir / "events.jsonl")

    def rows(self, t: float, cols: Mapping[str, np.ndarray], mode: np.ndarray) -> None:
        """One row per robot; ``cols`` holds every numeric column but t, robot, target, mode."""
        n = len(self.ids)
        names = [self.modes[m] for m in mode.tolist()]
        before = [cols[c].tolist() for c in ("x", "y", "theta", "v", "omega")]
        after = [
            cols[c].tolist()
            for c in ("d", "beta", "gamma", "d_meas", "beta_meas", "lost", "d0", "beta0", "obstacle")
        ]
        ts = repr(float(t))
        ids = self.ids.tolist()
        tg = self.target_ids.tolist()
        lines = []
        for i in range(n):
            head = f"{ts},{ids[i]},{tg[i]},"
            a = ",".join(repr(c[i]) for c in before)
            b = ",".join(repr(c[i]) for c in after)
            lines.append(f"{head}{a},{names[i]},{b}\n")
        self.trajectory.write("".join(lines))

    def event(self, record: Mapping[str, Any]) -> None:
        self.events.write(json.dumps(_jsonable(record), sort_keys=True, allow_nan=False) + "\n")

    def close(self) -> None:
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
        self.close()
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
    """Remove what an earlier run left in ``out_dir``: data, figures, renders, ``.part`` files."""
    names = DATA_FILES + DERIVED_FILES + VIEW_FILES
    for name in names + tuple(n + ".part" for n in names):
        path = out_dir / name
        if path.is_symlink() or path.is_file():
            path.unlink()
    # Only the files a render writes: a folder called "render" may hold a user's own files.
    render = out_dir / RENDER_FOLDER
    if render.is_dir() and not render.is_symlink():
        for path in (*render.glob("frame_[0-9][0-9][0-9][0-9].png"), render / "render.gif", render / "render.mp4"):
            if path.is_file():
                path.unlink()
