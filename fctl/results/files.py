"""The files of a run directory, read with the hardening a folder from anywhere needs.

A run folder is data that may come from anywhere (a colleague's archive, a damaged disk): every
reader here refuses symbolic links and non-regular files, never quotes a file's content in an
error, bounds the numbers it accepts, and raises ``ConfigError`` naming the file and the line,
column or key at fault. One exception is made on purpose: the last line of ``events.jsonl`` or
``trajectory.csv`` that lacks its newline and does not parse is a write the run never finished
(an interrupt, a full disk) and is left out, so a stopped run still reads up to its last tick.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.errors import ConfigError
from fctl.results.record import LATERAL_COLUMN, TRAJECTORY_COLUMNS, TRAJECTORY_FILES

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# The column contract of trajectory.csv, owned by the writer.
COLUMNS: tuple[str, ...] = TRAJECTORY_COLUMNS
REQUIRED: tuple[str, ...] = ("t", "robot", "x", "y", "theta", "mode")
# Numeric columns stored as (T, N) float arrays; NaN where a file lacks the column.
FLOAT_COLUMNS: tuple[str, ...] = tuple(
    c for c in COLUMNS if c not in ("t", "robot", "target", "mode")
)
# Columns only some runs have (a holonomic team's vy): read when the header names them, and
# then present in the float columns; absent otherwise.
OPTIONAL_COLUMNS: tuple[str, ...] = (LATERAL_COLUMN,)
# Header lines longer than this are not a trajectory header (and are not read whole).
MAX_HEADER = 4096
# A registered sensor's logged field (``gps.x``): the columns after the contract's.
SENSED_COLUMN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_]*")
# Numbers a run can hold (fctl.yaml_load.MAX_MAGNITUDE: worlds and missions are bounded alike).
MAX_MAGNITUDE = 1e9

Trajectory = tuple[FloatArray, IntArray, IntArray, IntArray, tuple[str, ...], dict[str, FloatArray]]


def own_file(path: Path) -> None:
    """Refuse a run file that is a symlink or not a regular file.

    A trajectory.csv linked to another file would have fctl read (and quote, in an error) a
    file the folder does not hold.
    """
    if path.is_symlink():
        raise ConfigError("is a symbolic link; run files must be regular files", path=str(path))
    if path.exists() and not path.is_file():
        raise ConfigError("is not a regular file", path=str(path))


def unreadable(exc: BaseException) -> str:
    """Why a file could not be read, in words; the exception's text may quote the file's
    content, so only its kind is reported."""
    if isinstance(exc, UnicodeDecodeError):
        return f"not UTF-8 text (byte {exc.start} of a line)"
    if isinstance(exc, OSError):
        return f"cannot read: {exc.strerror or type(exc).__name__}"
    return "unreadable rows: not numbers in the run directory format"


def _present(path: Path) -> bool:
    return path.is_file() or path.is_symlink()


def read_json(path: Path) -> dict[str, Any]:
    """A JSON object file (summary.json, scene.json, run.json); an absent file is ``{}``."""
    if not _present(path):
        return {}
    own_file(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, OSError) as exc:
        raise ConfigError(unreadable(exc), path=str(path)) from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"not JSON: {exc.msg}", path=str(path), key=f"line {exc.lineno}") from None
    if not isinstance(data, dict):
        raise ConfigError("expected a JSON object", path=str(path))
    return data


def try_read_json(path: Path) -> dict[str, Any] | None:
    """``read_json``, or None when the file is absent or is not a readable JSON object: for
    the batch's bookkeeping, where such a file only means "do the run (again)"."""
    if not _present(path):
        return None
    try:
        return read_json(path)
    except ConfigError:
        return None


def read_events(path: Path) -> list[dict[str, Any]]:
    """events.jsonl as a list of dicts; an absent file is no events."""
    if not _present(path):
        return []
    own_file(path)
    out: list[dict[str, Any]] = []
    with path.open(encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                if not line.endswith("\n"):
                    break  # the torn last line of a run that was stopped mid-write
                raise ConfigError(
                    f"not JSON: {exc.msg}", path=str(path), key=f"line {number}"
                ) from None
            if not isinstance(record, dict) or "t" not in record or "kind" not in record:
                raise ConfigError(
                    "an event needs 't' and 'kind'", path=str(path), key=f"line {number}"
                )
            problem = _bad_time(record["t"])
            if problem:
                raise ConfigError(f"'t' {problem}", path=str(path), key=f"line {number}")
            out.append(record)
    return out


def _bad_time(value: Any) -> str | None:
    """Why ``value`` is not a mission time (seconds from 0 to MAX_MAGNITUDE), or None.

    Every reader sorts, stamps and bins by time: a string, NaN or 1e300 there would fail
    far from the file (or silently misplace the record) instead of naming it.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"must be a number of seconds, got {type(value).__name__}"
    # A plain comparison refuses NaN and inf too, and needs no float() (which a JSON integer
    # of 400 digits would overflow).
    if not 0 <= value <= MAX_MAGNITUDE:
        return f"must be a time from 0 to {MAX_MAGNITUDE:g} s (finite, not negative)"
    return None


def trajectory_file(run_dir: str | Path) -> Path:
    """The run's trajectory: trajectory.csv, else trajectory.parquet (a run logged to Parquet);
    trajectory.csv when neither is there (the name a "missing" error gives). A run directory
    holding both is a CSV run with a Parquet export beside it (``fctl export``)."""
    folder = Path(run_dir)
    for name in TRAJECTORY_FILES:
        if _present(folder / name):
            return folder / name
    return folder / TRAJECTORY_FILES[0]


def read_trajectory(path: Path, mode_order: Sequence[str] = (), columns: Sequence[str] | None = None) -> Trajectory:
    """Parse trajectory.csv (or trajectory.parquet, by its suffix) into (t, robots, target,
    mode codes, mode names, float columns).

    Two C-speed ``np.loadtxt`` passes (numbers, then the mode strings) instead of a Python
    loop per row: half a million rows read in well under a second. ``columns`` (float column
    names) reads only those (and t, robot, target), without the mode pass: the other float
    columns come back all NaN and every mode code -1. A batch's results.csv needs five of the
    sixteen columns of each run (``fctl.metrics.windowed_metrics``), read in a quarter of the time.
    """
    own_file(path)
    wanted = set(columns) | {"t", "robot", "target"} if columns is not None else None
    if path.suffix == ".parquet":
        from fctl.results.parquet import read_columns

        header, col, modes = read_columns(path, None if wanted is None else sorted(wanted), columns is None)
        _require_columns(path, header)
        col = {name: col[name] for name in _numeric(header, wanted) if name in col}
        return _checked_grid(path, col, modes, mode_order, lambda row: f"row {row + 1}")
    header, skip = _csv_header(path)
    numeric = _numeric(header, wanted)
    col, mode_text = _csv_columns(path, header, skip, numeric, columns is None)
    modes = None
    if mode_text is not None:
        seen, code = np.unique(mode_text, return_inverse=True)
        modes = ([str(s) for s in seen], code.astype(np.int64))
    return _checked_grid(path, col, modes, mode_order, lambda row: f"line {_line_of_row(path, skip, row)}")


def _csv_header(path: Path) -> tuple[list[str], int]:
    """trajectory.csv's column names and how many lines they take (0: no header row, the
    architecture's column order)."""
    try:
        with path.open(encoding="utf-8") as f:
            header_line = f.readline(MAX_HEADER).strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(unreadable(exc), path=str(path)) from None
    header = [h.strip() for h in header_line.split(",")]
    if header[:1] != ["t"]:
        return list(COLUMNS), 0
    _require_columns(path, header)
    return header, 1


def _require_columns(path: Path, header: Sequence[str]) -> None:
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise ConfigError(f"missing column(s) {', '.join(missing)}", path=str(path), key="header")


def _numeric(header: Sequence[str], wanted: set[str] | None) -> list[str]:
    """The numeric columns to read, in the contract's order, then the sensed fields'."""
    sensed = [h for h in dict.fromkeys(header) if SENSED_COLUMN.fullmatch(h)]
    return [
        name
        for name in (*COLUMNS, *OPTIONAL_COLUMNS, *sensed)
        if name in header and name != "mode" and (wanted is None or name in wanted)
    ]


def _csv_columns(
    path: Path, header: list[str], skip: int, numeric: list[str], with_mode: bool
) -> tuple[dict[str, FloatArray], NDArray[np.str_] | None]:
    rows = _complete_rows(path, len(header), skip)
    try:
        values = np.loadtxt(
            path,
            delimiter=",",
            skiprows=skip,
            usecols=[header.index(c) for c in numeric],
            ndmin=2,
            encoding="utf-8",
            max_rows=rows,
        )
        mode_text = (
            np.loadtxt(
                path,
                delimiter=",",
                skiprows=skip,
                usecols=[header.index("mode")],
                dtype=str,
                ndmin=1,
                encoding="utf-8",
                max_rows=rows,
            )
            if with_mode
            else None
        )
    except (ValueError, OSError) as exc:
        raise ConfigError(unreadable(exc), path=str(path)) from None
    return {name: values[:, k] for k, name in enumerate(numeric)}, mode_text


def _checked_grid(
    path: Path,
    col: dict[str, FloatArray],
    modes: tuple[list[str], IntArray] | None,
    mode_order: Sequence[str],
    where: Callable[[int], str],
) -> Trajectory:
    """The (T, N) grid of a trajectory's columns, once its keys and magnitudes are checked
    (``where(row)``: how an error names a data row, a CSV line or a Parquet row)."""
    if col["t"].shape[0] == 0:
        raise ConfigError("no rows", path=str(path))
    _check_keys(path, col, where)
    for name, values_of in col.items():
        # NaN is how a run writes "no value"; beyond MAX_MAGNITUDE the figures overflow.
        if np.any(np.abs(values_of[~np.isnan(values_of)]) > MAX_MAGNITUDE):
            raise ConfigError(
                f"holds a value beyond ±{MAX_MAGNITUDE:g} (or infinite)", path=str(path), key=name
            )
    return _grid(col, modes, mode_order)


def _check_keys(path: Path, col: dict[str, FloatArray], where: Callable[[int], str]) -> None:
    """Refuse a row whose ``t`` or ``robot`` cannot index the (T, N) grid, naming its row.

    NaN elsewhere means "no value"; in these two columns it would become a tick or a robot
    of its own (and a negative time would sort before the run's start).
    """
    t, robot = col["t"], col["robot"]
    bad_t = ~(np.isfinite(t) & (t >= 0.0))
    bad_robot = ~(np.isfinite(robot) & (robot == np.round(robot)) & (robot >= 0.0))
    for name, bad, rule in (
        ("t", bad_t, "must be a time from 0 s (finite, not negative)"),
        ("robot", bad_robot, "must be a robot id (a whole number from 0)"),
    ):
        if np.any(bad):
            raise ConfigError(rule, path=str(path), key=f"{where(int(np.flatnonzero(bad)[0]))}, column {name}")


def _line_of_row(path: Path, skip: int, row: int) -> int:
    """The file line of data row ``row`` (0-based), counting lines as ``np.loadtxt`` does:
    blank and ``#`` lines hold no row. Only called on an error, so one more pass is cheap."""
    seen = -1
    with path.open(encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, start=1):
            if number <= skip or not line.split("#", 1)[0].strip():
                continue
            seen += 1
            if seen == row:
                return number
    return skip + row + 1


def _complete_rows(path: Path, fields: int, skip: int) -> int | None:
    """How many rows to read: None (all) unless the file ends in a torn row (no newline, a
    different number of fields than the header), which is left out."""
    try:
        with path.open("rb") as f:
            f.seek(0, 2)
            size = f.tell()
            if size == 0:
                return None
            f.seek(size - 1)
            if f.read(1) == b"\n":
                return None
            data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(unreadable(exc), path=str(path)) from None
    last = data[data.rfind(b"\n") + 1 :]
    if last.count(b",") + 1 == fields:
        return None
    return max(data.count(b"\n") - skip, 0)


def _grid(col: dict[str, FloatArray], modes: tuple[list[str], IntArray] | None, mode_order: Sequence[str]) -> Trajectory:
    """Rows to (T, N) arrays indexed by tick and robot (robots in id order); ``modes``: the
    sorted distinct mode names and each row's code into them, None: every mode code -1 and no
    names."""
    times, tick = np.unique(col["t"], return_inverse=True)
    robots, slot = np.unique(col["robot"].astype(np.int64), return_inverse=True)
    shape = (times.shape[0], robots.shape[0])

    mode = np.full(shape, -1, dtype=np.int64)
    names: list[str] = []
    if modes is not None:
        seen, code = modes
        names = list(dict.fromkeys([*mode_order, *seen]))
        remap = np.array([names.index(str(s)) for s in seen], dtype=np.int64)
        mode[tick, slot] = remap[code]

    target = np.zeros(shape, dtype=np.int64)
    if "target" in col:
        target[tick, slot] = col["target"].astype(np.int64)

    columns: dict[str, FloatArray] = {}
    for name in (*FLOAT_COLUMNS, *(c for c in OPTIONAL_COLUMNS if c in col), *(c for c in col if SENSED_COLUMN.fullmatch(c))):
        grid = np.full(shape, np.nan)
        if name in col:
            grid[tick, slot] = col[name]
        columns[name] = grid
    return times, robots, target, mode, tuple(names), columns


def bounds_warnings(run_dir: str | Path, limit: int = 5) -> list[str]:
    """One warning line per ``out_of_bounds`` event of a run (at most ``limit``, then a count).

    Lines are filtered as text before JSON parsing: a large run's events.jsonl is mostly
    other kinds, and this runs after every ``fctl run``.
    """
    path = Path(run_dir) / "events.jsonl"
    if not path.is_file():
        return []
    found = []
    with path.open() as f:
        for line in f:
            if '"out_of_bounds"' not in line:
                continue
            try:
                e = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(e, dict) and e.get("kind") == "out_of_bounds":
                found.append(e)
    out = [
        f"warning: R{e.get('robot')} left the world's bounds at t={float(e['t']):.2f} s "
        f"(x={float(e.get('x', math.nan)):.2f}, y={float(e.get('y', math.nan)):.2f})"
        for e in found[:limit]
    ]
    if len(found) > limit:
        out.append(f"warning: {len(found) - limit} more out_of_bounds events in {path}")
    return out
