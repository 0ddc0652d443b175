"""trajectory.csv as one Parquet table, through pyarrow: the schema a run logged to Parquet
has (``fctl.results.parquet``), scene.json and summary.json in the file's metadata."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from fctl.results import RunData
from fctl.results.parquet import trajectory_schema
from fctl.results.parquet import trajectory_table as rows_table
from fctl.results.record import trajectory_columns


def trajectory_table(run: RunData) -> Any:
    """A pyarrow Table with trajectory.csv's columns and rows (tick-major, robot order)."""
    present = run.mode >= 0  # (T, N): the robot has a row at this tick
    ticks, cols = np.nonzero(present)
    sensed = run.sensed
    columns = (*trajectory_columns(run.lateral), *sensed)
    values: dict[str, np.ndarray] = {
        "t": run.t[ticks],
        "robot": run.robots[cols],
        "target": run.target[ticks, cols],
        "lost": np.nan_to_num(run.lost[ticks, cols]),
    }
    for name in columns:
        if name not in values and name != "mode":
            values[name] = (sensed[name] if name in sensed else getattr(run, name))[ticks, cols]
    table = rows_table(trajectory_schema(columns), values, run.mode[ticks, cols], run.mode_names)
    metadata = {
        b"fctl.scene": json.dumps(run.scene).encode(),
        b"fctl.summary": json.dumps(run.summary).encode(),
    }
    return table.replace_schema_metadata(metadata)


def write_parquet(run: RunData, path: Path) -> Path:
    """Write ``trajectory_table(run)`` (zstd-compressed) to ``path``; returns ``path``
    (``fctl.export.export_run`` makes it atomic)."""
    from fctl.export import require

    pq = require("pyarrow.parquet", "parquet")
    pq.write_table(trajectory_table(run), str(path), compression="zstd")
    return path
