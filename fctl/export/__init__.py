"""``fctl export``: a run directory in the formats robotics tools read.

- ``mcap``: Foxglove's well-known schemas, JSON-encoded (opens in Foxglove as it is): robot
  poses (``/robots``, foxglove.PosesInFrame), a frame per robot (``/tf``), trails
  (``/trails``, foxglove.SceneUpdate), the world (``/world``), obstacle rays as laser scans
  (``/scan``, foxglove.LaserScan, from the run's sensed.npz when it has one), mode switches
  and events as log messages (``/events``, foxglove.Log). Needs the ``mcap`` package.
- ``parquet``: trajectory.csv as one Parquet table (same columns, ``mode`` dictionary-encoded,
  scene.json and summary.json in the file's metadata). Needs ``pyarrow``.
- ``npz``: the (ticks, robots) arrays of ``fctl.plot.load_run`` in one NumPy archive.

The optional packages are the ``export`` extra: ``pip install 'fctl[export]'``.

Typical use::

    export_run("runs/fig7", "parquet")        # runs/fig7/trajectory.parquet
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fctl.errors import ParameterError, did_you_mean

FORMATS = ("mcap", "parquet", "npz")
DEFAULT_NAMES = {"mcap": "run.mcap", "parquet": "trajectory.parquet", "npz": "run.npz"}
INSTALL_HINT = "install the export extra: pip install 'fctl[export]'"


def export_run(run_dir: str | Path, fmt: str, out: str | Path | None = None) -> Path:
    """Write the run in ``fmt`` to ``out`` (default: a file in the run directory)."""
    from fctl.results import load_run

    if fmt not in FORMATS:
        raise ParameterError(
            "format", f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}",
            hint=did_you_mean(fmt, FORMATS),
        )  # fmt: skip
    run = load_run(run_dir)
    target = Path(out) if out is not None else run.path / DEFAULT_NAMES[fmt]
    target.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "npz":
        from fctl.export.npz import write_npz

        return write_npz(run, target)
    if fmt == "parquet":
        from fctl.export.parquet import write_parquet

        return write_parquet(run, target)
    from fctl.export.foxglove import write_mcap

    return write_mcap(run, target)


def require(module: str, fmt: str) -> Any:
    """Import an optional backend, or say which extra installs it (ParameterError)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ParameterError(
            "format", f"--format {fmt} needs the {module} package", hint=INSTALL_HINT
        ) from None
