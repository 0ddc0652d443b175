"""A run as one NumPy ``.npz``: the (ticks, robots) arrays of ``fctl.plot.load_run``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from fctl.results import FLOAT_COLUMNS, RunData


def write_npz(run: RunData, path: Path) -> Path:
    """``t`` (T,), ``robots`` (N,), ``target`` and ``mode`` (T, N) int64 (mode indexes
    ``mode_names``; -1 no row), every float column of trajectory.csv as (T, N) float64 (NaN
    where a robot has no row; ``vy`` only for a run that logged it), and ``scene`` (scene.json as a JSON string)."""
    arrays = {name: getattr(run, name) for name in FLOAT_COLUMNS}
    if run.lateral:  # a holonomic team's lateral speeds, as trajectory.csv holds them
        arrays["vy"] = run.vy
    # A file object, not a name: np.savez would add ".npz" to a name without it.
    with path.open("wb") as fh:
        np.savez_compressed(
            fh,
            t=run.t,
            robots=run.robots,
            target=run.target,
            mode=run.mode,
            mode_names=np.array(run.mode_names, dtype=str),
            scene=np.array(json.dumps(run.scene)),
            **arrays,
        )
    return path
