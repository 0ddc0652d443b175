"""trajectory.parquet: a run's rows as Parquet, written streamed and read back as trajectory.csv is.

The same columns as trajectory.csv (``fctl.results.record.trajectory_columns`` and the
registered sensors' fields), one schema for the run's own log (``trajectory parquet``,
``fctl run --trajectory parquet``) and for ``fctl export --format parquet``: ``t`` and every
measured column float64, ``robot`` and ``target`` int32, ``lost`` int8, ``mode`` dictionary-encoded
strings. Every double is stored as it was computed, so a reader gets the arrays the CSV's
shortest-repr text reads back to, bit for bit.

The writer follows the run directory's rule (``fctl.results.record``): the file is written as
``trajectory.parquet.part`` and renamed when closed. An interrupt still closes it (the ticks
logged so far, whole, then the footer); a failed write (a full disk) removes it, since a
Parquet file cut short has no footer and reads as nothing. pyarrow is the ``export`` extra:
without it the run is refused before it starts (``require_pyarrow``).

Typical use::

    log = ParquetTrajectory(out / "trajectory.parquet", columns, modes, ids, target_ids)
    log.rows(t, cols, mode)      # every logged tick
    log.close()                  # out / "trajectory.parquet" appears, complete
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.errors import ConfigError, ParameterError

# Rows buffered before a row group is written: a few MB of columns in memory (a 10,000-robot
# team flushes every 13 ticks), and groups large enough that zstd and readers work well.
ROW_GROUP_ROWS = 131_072
INT32_COLUMNS = ("robot", "target")
INT8_COLUMNS = ("lost",)
INSTALL_HINT = "install the export extra: pip install 'fctl[export]'"


def require_pyarrow(what: str = "trajectory parquet") -> tuple[Any, Any]:
    """(pyarrow, pyarrow.parquet), or a ParameterError naming the extra that installs them."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ParameterError(
            "trajectory", f"{what} needs the pyarrow package", hint=INSTALL_HINT
        ) from None
    return pa, pq


def trajectory_schema(columns: Sequence[str]) -> Any:
    """The Arrow schema of a trajectory with ``columns`` (trajectory.csv's header)."""
    pa, _ = require_pyarrow()
    fields = []
    for name in columns:
        if name == "mode":
            kind = pa.dictionary(pa.int32(), pa.string())
        elif name in INT32_COLUMNS:
            kind = pa.int32()
        elif name in INT8_COLUMNS:
            kind = pa.int8()
        else:
            kind = pa.float64()
        fields.append(pa.field(name, kind))
    return pa.schema(fields)


def trajectory_table(
    schema: Any, values: Mapping[str, np.ndarray], mode: np.ndarray, mode_names: Sequence[str]
) -> Any:
    """A table of ``schema``: ``values`` by column name (flat, one entry per row), ``mode``
    the rows' codes into ``mode_names``."""
    pa, _ = require_pyarrow()
    arrays = []
    for field in schema:
        if field.name == "mode":
            names = pa.array(list(mode_names), type=pa.string())
            arrays.append(pa.DictionaryArray.from_arrays(pa.array(mode.astype(np.int32)), names))
        else:
            arrays.append(pa.array(np.asarray(values[field.name]).astype(field.type.to_pandas_dtype())))
    return pa.Table.from_arrays(arrays, schema=schema)


class ParquetTrajectory:
    """trajectory.parquet streamed under ``.part``: a row group every ``ROW_GROUP_ROWS`` rows."""

    def __init__(
        self,
        path: Path,
        columns: Sequence[str],
        mode_names: Sequence[str],
        ids: NDArray[np.int64],
        target_ids: NDArray[np.int64],
    ) -> None:
        _, pq = require_pyarrow()
        self.path = path
        self.tmp = path.with_name(path.name + ".part")
        self.schema = trajectory_schema(columns)
        self.modes = list(mode_names)
        self.ids, self.target_ids = ids, target_ids
        self.measured = [c for c in columns if c not in ("t", "robot", "target", "mode")]
        self.pending: list[dict[str, np.ndarray]] = []
        self.pending_rows = 0
        self.failed: Any = None  # an OutputWriteError once a write failed
        self.writer: Any = pq.ParquetWriter(str(self.tmp), self.schema, compression="zstd")

    def rows(self, t: float, cols: Mapping[str, np.ndarray], mode: np.ndarray) -> None:
        """One tick's rows (``cols``: every measured column, as ``RunWriter.rows`` takes them)."""
        if self.writer is None or self.failed is not None:
            return
        n = len(self.ids)
        tick = {c: np.array(cols[c], copy=True) for c in self.measured}
        tick["t"] = np.full(n, float(t))
        tick["mode"] = np.array(mode, copy=True)
        self.pending.append(tick)
        self.pending_rows += n
        if self.pending_rows >= ROW_GROUP_ROWS:
            self._flush()

    def _flush(self) -> None:
        if not self.pending:
            return
        ticks = len(self.pending)
        values = {c: np.concatenate([p[c] for p in self.pending]) for c in (*self.measured, "t")}
        values["robot"] = np.tile(self.ids, ticks)
        values["target"] = np.tile(self.target_ids, ticks)
        mode = np.concatenate([p["mode"] for p in self.pending])
        self.pending, self.pending_rows = [], 0
        table = trajectory_table(self.schema, values, mode, self.modes)
        try:
            self.writer.write_table(table, row_group_size=table.num_rows)
        except OSError as err:
            self._fail(err)
            raise self.failed from None

    def _fail(self, err: OSError) -> None:
        from fctl.results.record import OutputWriteError

        self.failed = OutputWriteError(self.path, err)
        writer, self.writer = self.writer, None
        with contextlib.suppress(Exception):
            writer.close()
        with contextlib.suppress(OSError):
            self.tmp.unlink()

    def close(self) -> None:
        """Write what is buffered and the footer, then rename; after a failed write, nothing."""
        if self.writer is None:
            return
        try:
            self._flush()
            writer, self.writer = self.writer, None
            writer.close()
            fd = os.open(self.tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        except OSError as err:
            if self.failed is None:
                self._fail(err)
            return
        except BaseException:
            self.writer = None
            with contextlib.suppress(OSError):
                self.tmp.unlink()
            raise
        os.replace(self.tmp, self.path)


# ---- reading ------------------------------------------------------------------------------


def read_columns(
    path: Path, wanted: Sequence[str] | None, with_mode: bool
) -> tuple[list[str], dict[str, np.ndarray], tuple[list[str], NDArray[np.int64]] | None]:
    """trajectory.parquet's header, its ``wanted`` columns as float64 (NaN where null; all
    but mode when None), and with ``with_mode`` the rows' (sorted distinct mode names, codes).

    Raises ConfigError naming the file (and column) when it is not a readable trajectory.
    """
    try:
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.parquet as pq
    except ImportError:
        raise ConfigError("reading it needs the pyarrow package", path=str(path), hint=INSTALL_HINT) from None

    try:
        file = pq.ParquetFile(str(path))
        header = list(file.schema_arrow.names)
    except (OSError, pa.ArrowException):
        raise ConfigError("not a Parquet file (or a damaged one)", path=str(path)) from None
    names = [c for c in (wanted if wanted is not None else header) if c in header and c != "mode"]
    try:
        table = file.read(columns=[*names, *(("mode",) if with_mode and "mode" in header else ())])
    except (OSError, pa.ArrowException):
        raise ConfigError("unreadable rows (a damaged Parquet file)", path=str(path)) from None
    col: dict[str, np.ndarray] = {}
    for name in names:
        try:
            numbers = pc.fill_null(table.column(name).cast(pa.float64()), float("nan"))
        except (pa.ArrowException, ValueError):
            raise ConfigError("holds values that are not numbers", path=str(path), key=name) from None
        col[name] = np.asarray(numbers.to_numpy(), dtype=np.float64)
    modes = None
    if with_mode and "mode" in header:
        try:
            text = table.column("mode").cast(pa.string())
        except (pa.ArrowException, ValueError):
            raise ConfigError("holds values that are not mode names", path=str(path), key="mode") from None
        if text.null_count:
            raise ConfigError("has rows without a mode", path=str(path), key="mode")
        seen = sorted(str(s) for s in pc.unique(text).to_pylist())
        codes = pc.index_in(text, value_set=pa.array(seen, type=pa.string())).to_numpy()
        modes = (seen, np.asarray(codes, dtype=np.int64))
    return header, col, modes
