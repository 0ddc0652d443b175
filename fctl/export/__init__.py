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
    export_run("runs/fig7", "mcap", "fig7.mcap", force=True)   # replaces an earlier fig7.mcap
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fctl.errors import ParameterError, did_you_mean
from fctl.results.record import EXPORT_NAMES

if TYPE_CHECKING:
    from fctl.results import RunData

FORMATS = ("mcap", "parquet", "npz")
DEFAULT_NAMES = EXPORT_NAMES
INSTALL_HINT = "install the export extra: pip install 'fctl[export]'"


def export_run(run_dir: str | Path, fmt: str, out: str | Path | None = None, *, force: bool = False) -> Path:
    """Write the run in ``fmt`` to ``out`` (default: ``DEFAULT_NAMES[fmt]`` in the run directory).

    ``out`` names a file, never a folder. An existing file is replaced only with ``force``,
    and never one of the run's own files (``fctl.export.target``). The file appears whole or
    not at all: a damaged run folder (``ConfigError`` naming the file and line or array) or an
    interrupt leaves no partial or temporary file.
    """
    from fctl.export.target import atomic_file, output_path
    from fctl.results import load_run

    if fmt not in FORMATS:
        raise ParameterError(
            "format", f"unknown format {fmt!r}; choose from {', '.join(FORMATS)}",
            hint=did_you_mean(fmt, FORMATS),
        )  # fmt: skip
    run = load_run(run_dir)
    target = output_path(run.path, fmt, out, force)
    write = _writer(fmt)
    with atomic_file(target) as tmp:
        write(run, tmp)
    return target


def _writer(fmt: str) -> Callable[[RunData, Path], Path]:
    """The format's writer, its optional package imported first (a missing one is reported
    before any file is made)."""
    if fmt == "npz":
        from fctl.export.npz import write_npz

        return write_npz
    if fmt == "parquet":
        from fctl.export.parquet import write_parquet

        require("pyarrow.parquet", "parquet")
        return write_parquet
    from fctl.export.foxglove import write_mcap

    require("mcap.writer", "mcap")
    return write_mcap


def require(module: str, fmt: str) -> Any:
    """Import an optional backend, or say which extra installs it (ParameterError)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ParameterError(
            "format", f"--format {fmt} needs the {module} package", hint=INSTALL_HINT
        ) from None
