"""Windowed formation metrics of a run, and the units of every results.csv column.

The summary's ``final_*`` errors are single last samples: one bad tick decides them. The
windowed metrics look at the whole tail of a run instead:

- ``error_rms_window``: RMS of the followers' formation position error over every logged
  sample at or after ``after`` (m);
- ``error_max_window``: the largest such sample (m);
- ``settle_time``: the first logged time from which every follower's error stays within
  ``tolerance`` to the end of the run (s); empty when the run ends outside it.

The position error (``fctl.results.measures.position_error``) is the one ``expect error`` bounds: |(d cos b, d sin b) - (d0 cos b0,
d0 sin b0)| from the true relative state and the active set-point. ``expect rms error < X
after T`` uses ``rms`` below, ``expect error < X after T`` is the windowed max, and ``expect
converged within TOL by T`` says ``settle_time <= T``.

Typical use::

    windowed_metrics(Path("runs/fig7"), Window(after=60.0, tolerance=0.05))
    metric_unit("error_rms_window")        # "m"
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fctl.errors import ConfigError
from fctl.results import position_error

FloatArray = NDArray[np.float64]

# The tolerance ``expect converged`` uses when none is written (fctl.dsl.schema).
DEFAULT_TOLERANCE = 0.05
WINDOW_METRICS = ("error_rms_window", "error_max_window", "settle_time")


@dataclass(frozen=True)
class Window:
    """Where the windowed metrics look: from ``after`` s (None: the second half of the run)
    on, and the settling ``tolerance`` in metres."""

    after: float | None = None
    tolerance: float = DEFAULT_TOLERANCE


def rms(values: FloatArray) -> float:
    """Root mean square of the finite values (NaN when there are none)."""
    v = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(v * v))) if v.size else math.nan


def settle_time(t: FloatArray, err: FloatArray, tolerance: float) -> float | None:
    """First time from which every column of (T, N) ``err`` stays <= ``tolerance``.

    NaN samples (a robot without a row at a tick) do not break settling. None when the last
    sample is outside the tolerance (the run never settled) or there is no sample at all.
    """
    if t.size == 0 or not np.isfinite(err).any():
        return None
    worst = np.where(np.isfinite(err), err, -np.inf).max(axis=1)
    outside = np.flatnonzero(worst > tolerance)
    if outside.size == 0:
        return float(t[0])
    last = int(outside[-1])
    return None if last == t.size - 1 else float(t[last + 1])


def window_values(
    t: FloatArray, err: FloatArray, duration: float, window: Window
) -> dict[str, float | None]:
    """The windowed metrics of (T, N) follower errors ``err`` at times ``t``, with the window
    start and the tolerance used (so results.csv says what its numbers mean)."""
    after = window.after if window.after is not None else 0.5 * duration
    tail = err[t >= after - 1e-9]
    finite = tail[np.isfinite(tail)]
    return {
        "error_rms_window": rms(finite) if finite.size else None,
        "error_max_window": float(finite.max()) if finite.size else None,
        "settle_time": settle_time(t, err, window.tolerance),
        "window_after": float(after),
        "settle_tolerance": float(window.tolerance),
    }


def windowed_metrics(run_dir: str | Path, window: Window = Window()) -> dict[str, float | None]:
    """The windowed metrics of a run directory (reads trajectory.csv's, or trajectory.parquet's,
    t, robot, target, d, beta, d0 and beta0 columns); {} without followers."""
    from fctl.results.files import read_trajectory, trajectory_file

    path = trajectory_file(run_dir)
    if not path.is_file() and not path.is_symlink():
        raise ConfigError("not a run directory: trajectory.csv is missing", path=str(run_dir), hint="run `fctl run` first")
    t, _, target, _, _, col = read_trajectory(path, columns=("d", "beta", "d0", "beta0"))
    followers = np.any(target > 0, axis=0)
    if t.size == 0 or not followers.any():
        return {}
    err = position_error(col["d"], col["beta"], col["d0"], col["beta0"])[:, followers]
    return window_values(t, err, float(t[-1]), window)


# Units of results.csv columns (and of summary.json numbers), for axis labels.
_UNITS: Mapping[str, str] = {
    "complete": "0/1",
    "collisions": "count",
    "min_robot_distance": "m",
    "min_obstacle_distance": "m",
    "lost_count": "count",
    "final_position_error_max": "m",
    "final_position_error_mean": "m",
    "final_d_error_max": "m",
    "final_d_error_mean": "m",
    "final_beta_error_max": "rad",
    "final_beta_error_mean": "rad",
    "final_gamma_max": "rad",
    "final_gamma_mean": "rad",
    "switches_total": "count",
    "expectations_passed": "0/1",
    "expectations_failed": "count",
    "wall_time": "s",
    "run_wall_time": "s",
    "duration": "s",
    "simulated_time": "s",
    "ticks": "count",
    "robots": "count",
    "control_rate": "Hz",
    "attempts": "count",
    "error_rms_window": "m",
    "error_max_window": "m",
    "settle_time": "s",
    "window_after": "s",
    "settle_tolerance": "m",
    "seed": "-",
}
_SI = {
    "length": "m",
    "angle": "rad",
    "time": "s",
    "rate": "Hz",
    "speed": "m/s",
    "angular_speed": "rad/s",
    "accel": "m/s^2",
    "angular_accel": "rad/s^2",
    "none": "-",
}


def known_metrics() -> tuple[str, ...]:
    """Every metric name results.csv may hold, except the per-mode ``mode_time_<mode>``."""
    return tuple(n for n in _UNITS if n not in ("seed", "attempts"))


def metric_unit(name: str) -> str:
    """The unit of a results.csv metric ("-" for a pure number, "" when unknown)."""
    if name.startswith("mode_time_"):
        return "robot-s"
    return _UNITS.get(name, "")


def parameter_unit(name: str) -> str:
    """The SI unit a swept parameter's bare number is in (``d0`` "m", ``beta0`` "rad",
    ``serial.k`` "-"), from the mission language's schema; "" when the name is unknown."""
    from fctl.dsl.schema import BLEND_SPECS, LEADER_SPECS, SECTION_SPECS, SETTING_SPECS, law_specs
    from fctl.registry.laws import law_names

    last = name.rsplit(".", 1)[-1]
    laws = [law_specs(law) for law in law_names()]
    tables = [*laws, BLEND_SPECS, *SECTION_SPECS.values(), LEADER_SPECS]
    tables.append(SETTING_SPECS)
    for table in tables:
        spec = table.get(last)
        if spec is not None and spec.kind in ("number", "interval"):
            return _SI.get(spec.dim, "")
        if spec is not None and spec.kind == "integer":
            return "-"
    return ""


def axis_label(name: str, unit: str) -> str:
    """``name [unit]``, or the name alone when the unit is unknown."""
    return f"{name} [{unit}]" if unit else name
