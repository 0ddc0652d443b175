"""One run of a batch, in whichever process a backend gives it, and its ``run.json`` record.

``execute_run`` is the same code on every backend: it empties the run's folder, calls the
runner (``mission_runner``, i.e. ``fctl.run.run_mission``, unless a test injects another), sorts
the outcome into ok / expectation_failed / failed, and writes ``run.json``: the spec's identity
and the outcome. A later batch reuses the folder only when ``run.json`` matches the new spec and
``summary.json`` says the run completed (``reusable_record``).

A worker that dies (a crash, a SIGKILL, a lost Ray worker) writes nothing; the backend that
notices writes the failed record instead (``write_record``).
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from fctl.batch.plan import RunSpec
from fctl.provenance import file_sha256, versions
from fctl.results.files import trajectory_file
from fctl.results.files import try_read_json as _read_json
from fctl.results.record import write_json
from fctl.run import RunOptions, RunOutcome, run_mission

Status = Literal["ok", "failed", "expectation_failed"]

# Statuses whose outputs are complete and would come out the same again: reused by a rerun.
FINISHED: frozenset[str] = frozenset({"ok", "expectation_failed"})

RECORD = "run.json"
LOG = "worker.log"

Runner = Callable[[RunSpec, Path], RunOutcome]


@dataclass(frozen=True)
class RunRecord:
    """How one run of a batch ended."""

    run_id: str
    status: Status
    reason: str = ""
    wall_time: float = 0.0  # s, the whole run in its worker: compile, simulate, plots
    # A crash, a kill or an interruption may go another way next time; a mission error or a
    # failed expectation will not, so --retries leaves those alone.
    retryable: bool = False
    attempts: int = 1  # 0: reused from an earlier batch
    # The group of runs it was made with in one process (fctl.batch.grouped): its number in
    # the batch (-1: none) and how many runs it held.
    group: int = -1
    group_size: int = 1


def mission_runner(spec: RunSpec, run_dir: Path) -> RunOutcome:
    """The default runner: ``fctl.run.run_mission`` with the spec's overrides and options."""
    options = RunOptions(
        out_dir=run_dir,
        overrides=spec.parameters,
        seed=spec.seed,
        dynamics=spec.dynamics,
        duration=spec.duration,
        plots=spec.plots,
    )
    return run_mission(spec.mission, options)


def classify(run_id: str, outcome: RunOutcome, wall_time: float) -> RunRecord:
    """Sort ``run_mission``'s outcome into ok / expectation_failed / failed (retryable unless
    the mission itself is wrong)."""
    if outcome.kind == "ok":
        return RunRecord(run_id, "ok", "", wall_time)
    reason = outcome.message or outcome.kind
    if outcome.kind == "usage_error":
        return RunRecord(run_id, "failed", reason, wall_time)
    if outcome.summary.get("complete") and outcome.summary.get("expectations_passed") is False:
        return RunRecord(run_id, "expectation_failed", reason, wall_time)
    return RunRecord(run_id, "failed", reason, wall_time, retryable=True)


def execute_run(
    spec: RunSpec, out_root: Path, runner: Runner = mission_runner, *, log: bool = False
) -> RunRecord:
    """Run ``spec`` into ``out_root/<run id>`` and write its ``run.json``; never raises.

    ``log`` sends this process's stdout and stderr (file descriptors, so C-level output from
    PyBullet too) to the run's ``worker.log``: only for a process that exists for this one run.
    """
    from fctl.errors import FctlError
    from fctl.results.outdir import FolderBusy, claim

    run_dir = out_root / spec.run_id
    try:
        with claim(run_dir, "the run's folder"):
            return _execute_claimed(spec, run_dir, runner, log)
    except FctlError as err:
        # FolderBusy: another process (a worker of a batch that was killed) still writes this
        # run; its folder is left alone, and the run counts as failed and may be retried.
        return RunRecord(spec.run_id, "failed", str(err), retryable=isinstance(err, FolderBusy))


def _execute_claimed(spec: RunSpec, run_dir: Path, runner: Runner, log: bool) -> RunRecord:
    # Whatever an earlier attempt left (a stale run.json above all) must not pass for this
    # one's. The folder itself stays: it is what this process holds locked.
    empty_folder(run_dir)
    if log:
        redirect_output(run_dir / LOG)
    start = time.perf_counter()
    inputs: dict[str, str] = {}
    try:
        outcome = runner(spec, run_dir)
        record = classify(spec.run_id, outcome, time.perf_counter() - start)
        recorded = outcome.summary.get("inputs")
        inputs = dict(recorded) if isinstance(recorded, dict) else {}
    except Exception as err:  # noqa: BLE001 - a bug in one run must not take the batch down
        (run_dir / "traceback.txt").write_text(traceback.format_exc())
        reason = f"{type(err).__name__}: {err}".splitlines()[0]
        record = RunRecord(
            spec.run_id, "failed", reason, time.perf_counter() - start, retryable=True
        )
    write_record(run_dir, spec, record, inputs)
    return record


def empty_folder(folder: Path) -> None:
    """Remove everything inside ``folder`` (a run's folder before its run writes again)."""
    for entry in folder.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


def redirect_output(path: Path) -> None:
    """Send this process's stdout and stderr (file descriptors 1 and 2) to ``path``."""
    sys.stdout.flush()
    sys.stderr.flush()
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)


def write_record(
    run_dir: Path,
    spec: RunSpec,
    record: RunRecord,
    inputs: dict[str, str] | None = None,
    extra: dict[str, Any] | None = None,
) -> None:
    """run.json: the spec, the outcome, and what else a rerun must find unchanged to reuse the
    run (``versions``: the software; ``inputs``: the files besides the mission, with hashes)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json(
        run_dir / RECORD,
        {
            "run_id": record.run_id,
            "mission": str(spec.mission),
            "spec": spec.identity(),
            "status": record.status,
            "reason": record.reason,
            "retryable": record.retryable,
            "wall_time": record.wall_time,
            "group": record.group,
            "group_size": record.group_size,
            "versions": versions(),
            "inputs": inputs or {},
            # How a grouped run was stepped (fctl.engine.stacked.stepper): "stacked" or "each (why)".
            **(extra or {}),
        },
    )


def read_record(run_dir: Path) -> RunRecord | None:
    """The record a worker wrote, or None when there is none (or it is unreadable)."""
    data = _read_json(run_dir / RECORD)
    return None if data is None else _record(data)


def _record(data: dict[str, Any]) -> RunRecord | None:
    if data.get("status") not in ("ok", "failed", "expectation_failed"):
        return None
    wall = data.get("wall_time")
    # A hand-edited run.json ("wall_time": "abc") is not a record: the run is redone.
    if isinstance(wall, bool) or not isinstance(wall, (int, float)) or not math.isfinite(wall):
        return None
    group, size = data.get("group", -1), data.get("group_size", 1)
    return RunRecord(
        str(data.get("run_id", "")),
        data["status"],
        str(data.get("reason", "")),
        float(wall),
        bool(data.get("retryable", False)),
        group=group if isinstance(group, int) and not isinstance(group, bool) else -1,
        group_size=size if isinstance(size, int) and not isinstance(size, bool) and size >= 1 else 1,
    )


def reusable_record(
    out_root: Path, spec: RunSpec, hashes: dict[str, str] | None = None
) -> RunRecord | None:
    """The record of a finished run of this very spec, or None when it has to run (again).

    ``hashes`` caches file hashes over the specs of one batch (they share their world).
    """
    run_dir = out_root / spec.run_id
    data = _read_json(run_dir / RECORD)
    if data is None or data.get("spec") != spec.identity():
        return None
    record = _record(data)
    if record is None or record.status not in FINISHED:
        return None
    summary = _read_json(run_dir / "summary.json")
    if summary is None or summary.get("complete") is not True:
        return None
    if not all(path.is_file() for path in (trajectory_file(run_dir), run_dir / "events.jsonl")):
        return None
    if not _same_inputs(data, hashes if hashes is not None else {}):
        return None
    return RunRecord(spec.run_id, record.status, record.reason, record.wall_time, attempts=0)


def _same_inputs(data: dict[str, Any], hashes: dict[str, str]) -> bool:
    """Whether the software and every input file (world, profile, URDFs, meshes) that run.json
    recorded are still the same: the mission's hash alone misses an edited world."""
    if data.get("versions") != versions():
        return False
    inputs = data.get("inputs")
    if not isinstance(inputs, dict):
        return False
    for name, digest in inputs.items():
        if name not in hashes:
            hashes[name] = file_sha256(Path(name))
        if hashes[name] != digest:
            return False
    return True


def read_summary(run_dir: Path) -> dict[str, Any]:
    """A run folder's summary.json, {} when it has none (or none that reads)."""
    return _read_json(run_dir / "summary.json") or {}


def describe_exit(exitcode: int | None) -> str:
    """Why a worker process ended without a record, in words."""
    if exitcode is None:
        return "worker did not exit"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"worker died: killed by {name}"
    return f"worker exited with status {exitcode} without a result"
