"""``results.csv``: one row per run of a batch, its parameters, outcome and summary metrics.

Columns, in order: ``run_id, mission``, each swept parameter (in the order swept), ``seed,
status, reason, attempts, run_wall_time``, then every numeric metric of the run's summary.json,
flattened: the top-level numbers as they are (``collisions``, ``min_robot_distance``,
``wall_time``: the simulation's own wall time, ...), booleans as 0/1, and

- ``final_<q>_error_max`` / ``_mean`` for q in position, d, beta: the absolute final error over
  followers; ``final_gamma_max`` / ``_mean`` likewise for the relative heading;
- ``switches_total``: automaton switches summed over robots;
- ``mode_time_<mode>``: robot-seconds spent in each mode, summed over robots;
- ``expectations_failed``: how many of the mission's expectations failed;
- ``error_rms_window``, ``error_max_window``, ``settle_time`` (with the ``window_after`` and
  ``settle_tolerance`` they used): the windowed metrics of ``fctl.metrics``, from the run's
  trajectory.csv.

``group`` is the number of the group of runs the run was made with in one process
(``fctl batch --group``), ``group_size`` how many runs that group held; for a grouped run
``run_wall_time`` is its share of the group's wall time (the group's over its size).
``status`` is ok, expectation_failed or failed; ``attempts`` is 0 for a run reused from an
earlier batch. A failed run's metric cells are empty (or hold what its partial summary had).
Floats are written with ``repr``: they read back to the same double.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fctl.batch.plan import RunSpec
from fctl.batch.worker import RunRecord, read_summary
from fctl.metrics import Window, windowed_metrics
from fctl.results.record import write_atomic

Row = dict[str, Any]

HEAD = ("run_id", "mission")
OUTCOME = ("seed", "status", "reason", "attempts", "run_wall_time", "group", "group_size")
# The metrics people sort and plot by first; any other number in a summary follows, by name.
LEADING_METRICS = (
    "complete",
    "collisions",
    "min_robot_distance",
    "min_obstacle_distance",
    "lost_count",
    "final_position_error_max",
    "final_position_error_mean",
    "final_d_error_max",
    "final_d_error_mean",
    "final_beta_error_max",
    "final_beta_error_mean",
    "final_gamma_max",
    "final_gamma_mean",
    "switches_total",
    "error_rms_window",
    "error_max_window",
    "settle_time",
    "window_after",
    "settle_tolerance",
    "expectations_passed",
    "expectations_failed",
    "wall_time",
)
# Summary keys that are descriptions of the run, not measurements of it.
NOT_METRICS = frozenset(
    {
        "name",
        "mission",
        "mission_sha256",
        "parameters",
        "versions",
        "command",
        "dynamics",
        "seed",
        "expectations",
    }
)


def flatten_summary(summary: Mapping[str, Any]) -> dict[str, float | int | None]:
    """The numeric metrics of a summary.json as flat columns (see the module docstring)."""
    out: dict[str, float | int | None] = {}
    for key, value in summary.items():
        if key in NOT_METRICS:
            continue
        if isinstance(value, bool):
            out[key] = int(value)
        elif isinstance(value, (int, float)) or value is None:
            # None is how summary.json writes a non-finite number (no obstacle: infinite distance).
            out[key] = value
    errors = summary.get("final_errors")
    if isinstance(errors, Mapping) and errors:
        for q, name in (
            ("position", "final_position_error"),
            ("d", "final_d_error"),
            ("beta", "final_beta_error"),
            ("gamma", "final_gamma"),
        ):
            values = [
                abs(float(e[q]))
                for e in errors.values()
                if isinstance(e, Mapping) and e.get(q) is not None
            ]
            if values:
                out[f"{name}_max"] = max(values)
                out[f"{name}_mean"] = sum(values) / len(values)
    switches = summary.get("switches")
    if isinstance(switches, Mapping):
        out["switches_total"] = sum(int(v) for v in switches.values())
    mode_time = summary.get("mode_time")
    if isinstance(mode_time, Mapping):
        totals: dict[str, float] = {}
        for per_robot in mode_time.values():
            if isinstance(per_robot, Mapping):
                for mode, seconds in per_robot.items():
                    totals[mode] = totals.get(mode, 0.0) + float(seconds)
        for mode in sorted(totals):
            out[f"mode_time_{mode}"] = totals[mode]
    expectations = summary.get("expectations")
    if isinstance(expectations, list):
        out["expectations_failed"] = sum(
            e.get("status", "passed" if e.get("passed") else "failed") == "failed"
            for e in expectations
            if isinstance(e, Mapping)
        )
    return out


def _windowed(run_dir: Path, window: Window) -> dict[str, float | None]:
    from fctl.errors import FctlError
    from fctl.results.files import trajectory_file

    if not trajectory_file(run_dir).is_file():
        return {}
    try:
        return windowed_metrics(run_dir, window)
    except (FctlError, OSError, ValueError):
        # An unreadable trajectory leaves the windowed cells empty; the run's status says why.
        return {}


class Measured:
    """The windowed metrics of runs read as they end (``note``, ``fctl.batch.scheduler.execute``'s
    ``ended``): reading a run's trajectory then overlaps the batch's next runs instead of
    following the last one. ``by_run`` is ``result_rows``' ``measured``."""

    def __init__(self, out_dir: Path, window: Window | None = None) -> None:
        self.out_dir = out_dir
        self.window = window or Window()
        self.by_run: dict[str, dict[str, float | None]] = {}

    def note(self, record: RunRecord) -> None:
        if record.status != "failed":
            self.by_run[record.run_id] = _windowed(self.out_dir / record.run_id, self.window)


def result_rows(
    specs: Sequence[RunSpec],
    records: Sequence[RunRecord],
    out_dir: Path,
    window: Window | None = None,
    measured: Mapping[str, dict[str, float | None]] | None = None,
) -> list[Row]:
    """One row per run, in plan order; metrics read from each run folder's summary.json and,
    for the windowed metrics, its trajectory.csv (``window``: default ``Window()``), unless
    ``measured`` holds them already (``Measured``, read under the same window)."""
    window = window or Window()
    measured = measured or {}
    rows = []
    for spec, record in zip(specs, records, strict=True):
        summary = read_summary(out_dir / spec.run_id)
        row: Row = {"run_id": spec.run_id, "mission": spec.mission_name}
        row.update(spec.parameters)
        row.update(
            seed=spec.seed if spec.seed is not None else summary.get("seed", ""),
            status=record.status,
            reason=record.reason,
            attempts=record.attempts,
            run_wall_time=record.wall_time,
            # The process group it ran in (fctl.batch.grouped); empty for a reused run.
            group=record.group if record.group >= 0 and record.attempts > 0 else None,
            group_size=record.group_size if record.attempts > 0 else None,
        )
        # A parameter that is also a summary number (``duration``) keeps the swept value.
        row.update({k: v for k, v in flatten_summary(summary).items() if k not in row})
        if record.status != "failed":
            known = measured.get(spec.run_id)
            row.update(known if known is not None else _windowed(out_dir / spec.run_id, window))
        rows.append(row)
    return rows


def parameter_names(specs: Sequence[RunSpec]) -> list[str]:
    """The swept names over all specs, in the order first swept (missions may sweep different ones)."""
    return list(dict.fromkeys(name for spec in specs for name, _ in spec.parameters))


def columns(rows: Sequence[Row], params: Sequence[str]) -> list[str]:
    """Every column of ``rows`` in results.csv order."""
    fixed = {*HEAD, *params, *OUTCOME}
    metrics = {k for row in rows for k in row if k not in fixed}
    leading = [m for m in LEADING_METRICS if m in metrics]
    return [*HEAD, *params, *OUTCOME, *leading, *sorted(metrics - set(leading))]


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_results(path: Path, rows: Sequence[Row], params: Sequence[str]) -> Path:
    """Write ``rows`` as CSV, atomically (a reader never sees half a file); returns ``path``."""
    cols = columns(rows, params)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in cols])
    write_atomic(path, buf.getvalue())
    return path
