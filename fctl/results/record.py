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
import importlib
import json
import math
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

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


# ---- trajectory rows: repr's bytes, formatted for a whole tick at once ----------------------

# A trajectory row's float columns before and after its mode name (TRAJECTORY_COLUMNS' order);
# fctl.engine.stacked formats a group's rows with them too.
_FLOATS = tuple(c for c in TRAJECTORY_COLUMNS if c not in KEY_COLUMNS)
BEFORE_MODE = _FLOATS[: _FLOATS.index("mode")]
AFTER_MODE = _FLOATS[_FLOATS.index("mode") + 1 :]

# The vectorised path covers the doubles repr writes positionally (no exponent) with a decimal
# exponent E in [-4, 13]: 1e-4 <= |x| < 1e14. repr switches to exponent notation below 1e-4,
# and stopping at 1e14 (repr goes on to 1e16) keeps every integer digit inside the 17 digits
# computed. Zeros, subnormals, nan, inf, other magnitudes, powers of two (their rounding
# interval is lopsided) and exact ties go through repr itself: rare in a trajectory.
_FAST_MIN, _FAST_MAX = 1e-4, 1e14
# Below this many robots a tick goes through repr per value (RunWriter._rows_by_repr), or its
# compiled twin where numba is loaded (fctl.results.compiled_text): the vectorised path's fixed
# cost (~0.6 ms) exceeds repr's ~0.5 us per value until a few hundred robots (bench/log_cost.py).
VECTOR_MIN_ROBOTS = 256
_POW5 = np.array([5**k for k in range(21)], dtype=np.uint64)  # 5**20 < 2**47
_U = np.uint64
_MANTISSA = _U((1 << 52) - 1)
_LOW32 = _U(0xFFFFFFFF)
# A value's text is a fixed-width field of bytes with NUL where there is nothing (see rows):
# sign (1), "0." and zeros before the first digit (5), 17 digits each with a slot for the
# point after it (34), the "0" of ".0" (1). 41 also holds the longest repr of a double (24).
_FIELD = 41
_COLUMN = np.arange(17)
_ZERO_TEXT = np.frombuffer(b"0.0", dtype=np.uint8)
_TRIPLES = np.array([list(f"{i:03d}".encode()) for i in range(1000)], dtype=np.uint8)
_ZERO, _POINT, _MINUS = ord("0"), ord("."), ord("-")
# The "0.000" before the digits of 0.0001 <= |x| < 1, by -E (row 0: nothing, for E >= 0).
_LEADING = np.array(
    [[0] * 5] + [[_ZERO, _POINT] + [_ZERO] * z + [0] * (3 - z) for z in range(4)], dtype=np.uint8
)


def _shortest_digits(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """repr's digits of positive normal doubles ``a`` in [1e-4, 1e14), in exact integer maths.

    Returns (digits, E, ok): ``digits`` the shortest decimal that reads back to ``a`` (ties
    broken towards the nearer one, as repr does), padded with zeros to 17 digits, its first
    digit standing for 10**E; ``ok`` False where the value must go through repr instead.

    Why it is exact: ``a = m * 2**q`` with a 53-bit ``m``, so ``a * 10**k * 2**r`` with
    ``k = 16 - E`` and ``r = -q - k`` is the integer ``N = m * 5**k`` (< 2**100, kept as two
    64-bit halves): its top bits are the 17-digit truncation of ``a``, its low ``r`` bits the
    remainder, and half an ulp of ``a`` is ``5**k / 2`` in its units. Shortest: a decimal of at
    most 15 digits that reads back to ``a`` is ``a`` rounded to 15 digits (DBL_DIG); otherwise
    the nearest 16-digit decimal if it reads back, else the nearest 17-digit one. Reading back
    means lying strictly within half an ulp of ``a``, whose neighbours are equally far (not so
    for powers of two, left to repr); a distance of exactly half an ulp is left to repr too.
    """
    bits = a.view(np.uint64)
    frac = bits & _MANTISSA
    m = frac | _U(1 << 52)
    q = (bits >> _U(52)).astype(np.int64) - 1075
    e = np.floor(np.log10(a)).astype(np.int64)  # may be off by one next to a power of ten
    k = 16 - e
    r = -q - k
    # r <= 56 keeps 100 * 2**r (the 15-digit step in N's units) within 63 bits; in the domain
    # r lies in [4, 48], so the bound only guards the arithmetic.
    ok = (frac != 0) & (k >= 0) & (k <= 20) & (r >= 1) & (r <= 56)
    kc = np.clip(k, 0, 20)
    rc = np.clip(r, 1, 56).astype(np.uint64)
    f = _POW5[kc]
    m0, m1, f0, f1 = m & _LOW32, m >> _U(32), f & _LOW32, f >> _U(32)
    lo = m0 * f0
    mid = m1 * f0 + m0 * f1  # < 2**54: no overflow
    low = lo + (mid << _U(32))  # wraps modulo 2**64; the carry goes to the high half
    high = m1 * f1 + (mid >> _U(32)) + (low < lo).astype(np.uint64)
    i17 = (high << (_U(64) - rc)) | (low >> rc)  # floor(a * 10**k) < 2**57
    rem = low & ((_U(1) << rc) - _U(1))
    ok &= (i17 >= _U(10**16)) & (i17 < _U(10**17))  # E was right
    ulp = f  # one ulp of a is 5**k in N's units: read-back needs 2 * distance < ulp
    chosen = np.zeros_like(i17)
    done = ~ok
    for step in (_U(100), _U(10), _U(1)):  # 15, 16, 17 digits
        low_d = i17 % step
        below = low_d * (_U(1) << rc) + rem  # N minus the p-digit truncation, in N's units
        span = step << rc
        up = _U(2) * below > span
        dist = np.where(up, span - below, below)
        tie = _U(2) * below == span
        fits = _U(2) * dist < ulp
        edge = _U(2) * dist == ulp
        take = ~done & fits & ~tie
        ok &= ~(~done & (tie | edge))  # ambiguous at this precision: repr decides
        done |= ~ok
        rounded = (i17 // step + up.astype(np.uint64)) * step
        chosen = np.where(take, rounded, chosen)
        done |= take
    ok &= done
    carry = chosen == _U(10**17)  # 9.99..95 rounded up to 10.0
    chosen = np.where(carry, _U(10**16), chosen)
    return chosen, e + carry, ok


def _positional(neg: np.ndarray, digits: np.ndarray, e: np.ndarray) -> np.ndarray:
    """The text of -1**neg * digits * 10**(e - 16) as repr writes it for E in [-4, 14], as
    (n, _FIELD) uint8 rows with NUL bytes where nothing is written."""
    n = digits.size
    # The 17 digits, three at a time through a table (integer-to-text casts cost more): digits
    # >= 10**16, so its 18-digit form starts with a zero, dropped.
    chunks = np.empty((n, 6), dtype=np.uint64)
    rest = digits
    for i in range(5, -1, -1):
        rest, chunks[:, i] = np.divmod(rest, _U(1000))
    d = _TRIPLES[chunks].reshape(n, 18)[:, 1:]
    # Digits kept: up to the last non-zero one, and at least the integer part; a point after
    # digit E (E >= 0), NUL everywhere else in the digit-and-point slots.
    last = 16 - np.argmax(d[:, ::-1] != _ZERO, axis=1)
    keep = np.maximum(e + 1, last + 1)
    slots = np.empty((n, 17, 2), dtype=np.uint8)
    slots[:, :, 0] = d * (_COLUMN < keep[:, None])
    slots[:, :, 1] = (_COLUMN == e[:, None]) * np.uint8(_POINT)
    out = np.zeros((n, _FIELD), dtype=np.uint8)
    out[:, 0] = neg * np.uint8(_MINUS)
    out[:, 1:6] = _LEADING[np.maximum(-e, 0)]
    out[:, 6:40] = slots.reshape(n, 34)
    out[:, 40] = ((e >= 0) & (last <= e)) * np.uint8(_ZERO)  # the 0 of ".0"
    return out


def format_floats(values: np.ndarray) -> np.ndarray:
    """The bytes of ``repr(float(v))`` for every ``v`` of a float array, as (n, 25) uint8 rows
    padded with NUL bytes (anywhere in a row: a reader drops every NUL)."""
    x = np.ascontiguousarray(values, dtype=np.float64).ravel()
    a = np.abs(x)
    out = np.zeros((x.size, _FIELD), dtype=np.uint8)
    fast = (a >= _FAST_MIN) & (a < _FAST_MAX)  # False for nan
    idx = np.flatnonzero(fast)
    if idx.size:
        digits, e, ok = _shortest_digits(a[idx])
        good = idx[ok]
        out[good] = _positional(x[good] < 0, digits[ok], e[ok])
        fast[idx[~ok]] = False
    # Zeros, common in a trajectory (a leader's relative columns, unused gains): "0.0", "-0.0".
    zero = np.flatnonzero(a == 0.0)
    out[zero, 1:4] = _ZERO_TEXT
    out[zero, 0] = np.signbit(x[zero]) * np.uint8(_MINUS)
    fast[zero] = True
    slow = np.flatnonzero(~fast)
    if slow.size:
        # repr once per distinct double (by bits, so -0.0 and nan payloads stay apart): the
        # rounding noise left to repr (|v| ~ 1e-16) repeats across robots.
        bits, where = np.unique(x[slow].view(np.uint64), return_inverse=True)
        out[slow] = _text_fields([repr(v) for v in bits.view(np.float64).tolist()], _FIELD)[where]
    return out


def format_columns(columns: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Trajectory columns of equal length as NUL-padded (n, width) uint8 rows: the bytes of
    ``repr`` of each element of ``column.tolist()``. Float columns go through one
    ``format_floats`` call (its fixed cost paid once a tick, not once a column)."""
    arrays = [np.ravel(np.asarray(c)) for c in columns]
    # float16/32 values are doubles exactly, and tolist() makes them Python floats.
    floats = [i for i, v in enumerate(arrays) if v.dtype.kind == "f" and v.dtype.itemsize <= 8]
    out: list[np.ndarray] = []
    for v in arrays:
        if v.dtype.kind in "iu":
            out.append(v.astype("S21").view(np.uint8).reshape(v.size, 21))  # str(int)
        else:
            out.append(_text_fields([repr(x) for x in v.tolist()]) if v.dtype.kind != "f" else v)
    if floats:
        text = format_floats(np.concatenate([arrays[i] for i in floats]))
        for i, part in zip(floats, np.split(text, len(floats)), strict=True):
            out[i] = part
    return out


def _text_fields(texts: Sequence[str], width: int = 0) -> np.ndarray:
    """Strings as (n, width) uint8 rows, UTF-8, padded with NUL bytes on the right."""
    encoded = [s.encode("utf-8") for s in texts]
    width = max([width, 1, *map(len, encoded)])
    return np.array(encoded, dtype=f"S{width}").view(np.uint8).reshape(len(encoded), width)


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
        # The constant columns, formatted once: "robot,target," per robot and "mode," per mode.
        self.head_texts = [
            f"{i},{g}" for i, g in zip(self.ids.tolist(), self.target_ids.tolist(), strict=True)
        ]
        self.heads = _text_fields(
            [f"{i},{g}," for i, g in zip(self.ids.tolist(), self.target_ids.tolist(), strict=True)]
        )
        if any("\0" in m for m in self.modes):
            # NUL is the padding that rows() strips; no mission can name a mode with it.
            raise ValueError("a mode name contains a NUL character")
        self.mode_fields = _text_fields([f"{m}," for m in self.modes])
        self.compiled_rows = _compiled_rows(self.head_texts, self.modes, len(self.before))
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

        The bytes are those of ``repr`` per value (see ``format_columns``), and the tick goes to
        the file in one write, so a failed write keeps whole ticks only. A Parquet trajectory
        takes the arrays as they are.
        """
        if self.format == "parquet":
            self.trajectory.rows(t, cols, mode)
            return
        n = len(self.ids)
        if n < VECTOR_MIN_ROBOTS:
            data = None if self.compiled_rows is None else self.compiled_rows(t, [cols[c] for c in (*self.before, *self.after)], mode)
            self.trajectory.write(self._rows_by_repr(t, cols, mode) if data is None else data)
            return
        before = format_columns([cols[c] for c in self.before])
        after = format_columns([cols[c] for c in self.after])
        comma = np.full((n, 1), ord(","), dtype=np.uint8)
        head = np.frombuffer(repr(float(t)).encode() + b",", dtype=np.uint8)
        # Fixed-width fields in column order; the NUL bytes that pad them are removed from the
        # whole tick at once.
        fields = [np.broadcast_to(head, (n, head.size)), self.heads]
        for text in before:
            fields += [text, comma]
        fields.append(self.mode_fields[mode])
        for text in after:
            fields += [text, comma]
        fields[-1] = np.full((n, 1), ord("\n"), dtype=np.uint8)
        self.trajectory.write(np.concatenate(fields, axis=1).tobytes().translate(None, b"\0"))

    def _rows_by_repr(self, t: float, cols: Mapping[str, np.ndarray], mode: np.ndarray) -> str:
        """The same bytes through ``repr`` per value, a column at a time: cheaper than the
        vectorised path's fixed cost (~150 numpy calls) for small teams."""
        ts = repr(float(t))
        texts = [[f"{ts},{h}" for h in self.head_texts]]
        texts += [list(map(repr, cols[c].tolist())) for c in self.before]
        texts.append([self.modes[m] for m in mode.tolist()])
        texts += [list(map(repr, cols[c].tolist())) for c in self.after]
        return "".join(line + "\n" for line in map(",".join, zip(*texts, strict=True)))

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


# A tick's rows (time, columns, modes) as bytes, or None for columns repr's path must take.
RowFormatter = Callable[[float, Sequence[np.ndarray], np.ndarray], "bytes | None"]


def _compiled_rows(heads: Sequence[str], modes: Sequence[str], before: int) -> RowFormatter | None:
    """``fctl.results.compiled_text.TickRows`` for a small team's rows where numba is loaded
    already (a run on the fast kernels: no import paid for it), else None (repr's path)."""
    if "numba" not in sys.modules:
        return None
    try:
        rows: RowFormatter = importlib.import_module("fctl.results.compiled_text").TickRows(heads, modes, before)
    except ImportError:
        return None
    return rows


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
