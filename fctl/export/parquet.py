"""trajectory.csv as one Parquet table, through pyarrow."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from fctl.results import RunData
from fctl.results.record import trajectory_columns

INT_COLUMNS = ("robot", "target", "lost")


def trajectory_table(run: RunData) -> Any:
    """A pyarrow Table with trajectory.csv's columns and rows (tick-major, robot order)."""
    from fctl.export import require

    pa = require("pyarrow", "parquet")
    present = run.mode >= 0  # (T, N): the robot has a row at this tick
    ticks, cols = np.nonzero(present)
    columns: dict[str, Any] = {}
    for name in trajectory_columns(run.lateral):
        if name == "t":
            columns[name] = pa.array(run.t[ticks])
        elif name == "robot":
            columns[name] = pa.array(run.robots[cols].astype(np.int32))
        elif name == "target":
            columns[name] = pa.array(run.target[ticks, cols].astype(np.int32))
        elif name == "mode":
            names = pa.array(list(run.mode_names), type=pa.string())
            codes = pa.array(run.mode[ticks, cols].astype(np.int32))
            columns[name] = pa.DictionaryArray.from_arrays(codes, names)
        elif name == "lost":
            columns[name] = pa.array(np.nan_to_num(run.lost[ticks, cols]).astype(np.int8))
        else:
            columns[name] = pa.array(getattr(run, name)[ticks, cols])
    metadata = {
        b"fctl.scene": json.dumps(run.scene).encode(),
        b"fctl.summary": json.dumps(run.summary).encode(),
    }
    return pa.table(columns).replace_schema_metadata(metadata)


def write_parquet(run: RunData, path: Path) -> Path:
    """Write ``trajectory_table(run)`` (zstd-compressed) to ``path``; returns ``path``
    (``fctl.export.export_run`` makes it atomic)."""
    from fctl.export import require

    pq = require("pyarrow.parquet", "parquet")
    pq.write_table(trajectory_table(run), str(path), compression="zstd")
    return path
