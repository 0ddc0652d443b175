"""Running a planned batch: reuse what is done, run the rest on a backend, retry, report.

Typical use::

    specs = plan_batch([Path("missions/fig7.mission")], {"alpha_s": ("0.2", "0.4")}, range(4))
    result = run_batch(specs, Path("runs/sweep"), jobs=2)
    result.results_csv      # runs/sweep/results.csv, one row per run
    result.index_html       # runs/sweep/index.html, the gallery

``runner`` is the seam for tests: any picklable ``(spec, run_dir) -> RunOutcome`` function that
the worker processes can import.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal, Protocol

from fctl.batch.plan import RunSpec
from fctl.batch.worker import Runner, RunRecord, mission_runner, reusable_record
from fctl.errors import ParameterError, PathError
from fctl.metrics import Window
from fctl.paths import inside

Backend = Literal["local", "ray"]

POLL = 0.25  # s between progress redraws (and timeout checks) while no run ends


DEFAULT_GROUP = 32  # runs of one mission stepped together in one process (fctl.batch.grouped)


class Executor(Protocol):
    """What a backend does: start groups of runs, report the runs that ended, stop the rest."""

    slots: int  # how many groups (processes, tasks) may be in flight at once
    parallel: int  # how many of them actually run at once (CPUs): how far to split a sweep

    def submit_group(self, specs: Sequence[RunSpec], group: int) -> None: ...

    def wait(self, timeout: float) -> list[RunRecord]: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class BatchResult:
    """A batch's records in plan order, and the files written at its end."""

    out_dir: Path
    specs: tuple[RunSpec, ...]
    records: tuple[RunRecord, ...]
    results_csv: Path
    index_html: Path
    plots: tuple[Path, ...]

    @property
    def ran(self) -> int:
        return sum(r.attempts > 0 for r in self.records)

    @property
    def reused(self) -> int:
        return sum(r.attempts == 0 for r in self.records)

    def count(self, status: str) -> int:
        return sum(r.status == status for r in self.records)


def default_jobs() -> int:
    """The CPUs this process may use (its affinity mask where the platform has one)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def make_executor(
    backend: Backend,
    out_dir: Path,
    runner: Runner,
    jobs: int,
    *,
    address: str | None = None,
    timeout: float | None = None,
    draws: bool = True,
) -> Executor:
    """``draws``: some run draws figures (the local backend preloads plotting for it)."""
    if backend == "local":
        from fctl.batch.local import LocalExecutor

        return LocalExecutor(out_dir, runner, jobs, timeout, draws)
    if backend == "ray":
        from fctl.batch.ray_backend import RayExecutor

        return RayExecutor(out_dir, runner, jobs, address)
    raise ParameterError("backend", f"unknown backend {backend!r}", hint="local or ray")


class Progress(Protocol):
    def __call__(self, done: int, failed: int, total: int) -> None: ...


def plan_groups(specs: Sequence[RunSpec], size: int, parallel: int) -> list[list[RunSpec]]:
    """The groups of runs a batch hands its backend, in plan order.

    Runs of one mission under the same options (``fctl.batch.grouped.group_key``) share groups
    of at most ``size``; a sweep smaller than ``size`` x ``parallel`` is split evenly so that
    every CPU gets a group.
    """
    from fctl.batch.grouped import group_key

    by_key: dict[tuple[object, ...], list[RunSpec]] = {}
    for spec in specs:
        by_key.setdefault(group_key(spec), []).append(spec)
    groups = []
    for runs in by_key.values():
        chunk = max(1, min(size, math.ceil(len(runs) / max(parallel, 1))))
        groups += [runs[i : i + chunk] for i in range(0, len(runs), chunk)]
    return groups


def execute(
    specs: Sequence[RunSpec],
    executor: Executor,
    retries: int = 0,
    progress: Progress | None = None,
    group: int = 1,
    ended: Callable[[RunRecord], None] | None = None,
) -> dict[str, RunRecord]:
    """Run every spec on ``executor``, retrying retryable failures up to ``retries`` times.

    ``group``: at most this many runs of one mission share a process (1: a process per run).
    A retry runs alone: a run that failed in a group is not given the chance to take it down
    again. ``ended`` gets each run's final record once the slots its group freed are given to
    the next groups, so that what it does (read the run's files) overlaps their runs. Returns the
    final record per run id. On an interrupt the runs still going are stopped.
    """
    by_id = {s.run_id: s for s in specs}
    queue = deque((g, 1) for g in plan_groups(specs, group, executor.parallel))
    attempt: dict[str, int] = {}
    final: dict[str, RunRecord] = {}
    open_runs: dict[int, int] = {}  # group number -> its runs still going
    done: list[RunRecord] = []  # final records not yet given to ``ended``
    number = 0
    failed = 0
    try:
        while queue or open_runs:
            while queue and len(open_runs) < executor.slots:
                runs, n = queue.popleft()
                executor.submit_group(runs, number)
                for spec in runs:
                    attempt[spec.run_id] = n
                open_runs[number] = len(runs)
                number += 1
            _hand_over(done, ended)
            for record in executor.wait(POLL):
                open_runs[record.group] -= 1
                if not open_runs[record.group]:
                    del open_runs[record.group]
                n = attempt[record.run_id]
                if record.status == "failed" and record.retryable and n <= retries:
                    queue.append(([by_id[record.run_id]], n + 1))
                    continue
                final[record.run_id] = replace(record, attempts=n)
                done.append(final[record.run_id])
                # Only crashed runs: an expectation failure is a finished run, which the
                # batch summary counts apart, and the bar must agree with it.
                failed += record.status == "failed"
            if progress is not None:
                progress(len(final), failed, len(specs))
    finally:
        executor.close()
    _hand_over(done, ended)
    return final


def _hand_over(done: list[RunRecord], ended: Callable[[RunRecord], None] | None) -> None:
    if ended is not None:
        for record in done:
            ended(record)
    done.clear()


def _write_views(out_dir: Path, rows: Sequence[dict[str, object]]) -> None:
    """A ``view.html`` in every finished run's folder, for the gallery to link."""
    from fctl.errors import FctlError
    from fctl.view import write_view

    for row in rows:
        run_dir = out_dir / str(row["run_id"])
        if row.get("status") == "failed":
            continue
        # A reused run's page is as current as the run; one that ran now gets a new page.
        if row.get("attempts") == 0 and (run_dir / "view.html").is_file():
            continue
        try:
            write_view(run_dir)
        except (FctlError, OSError):
            # A run whose files cannot be drawn keeps its row; the gallery shows no link.
            continue


def _fill_thumbnails(
    out_dir: Path, specs: Sequence[RunSpec], records: Sequence[RunRecord]
) -> None:
    """Gallery thumbnails for the runs reused without figures (made by a ``--plots none``
    batch): the runs that ran now drew their own, in their workers."""
    from fctl.plot.kinds import plot_mode
    from fctl.plot.thumbs import fill_thumbnails

    fill_thumbnails(
        out_dir / s.run_id
        for s, r in zip(specs, records, strict=True)
        if r.attempts == 0 and r.status != "failed" and plot_mode(s.plots) != "none"
    )


def run_batch(
    specs: Sequence[RunSpec],
    out_dir: Path,
    *,
    backend: Backend = "local",
    jobs: int | None = None,
    address: str | None = None,
    retries: int = 0,
    timeout: float | None = None,
    runner: Runner = mission_runner,
    progress: Progress | None = None,
    aggregate_plots: bool = True,
    window: Window | None = None,
    metrics: Sequence[str] | None = None,
    group: int = DEFAULT_GROUP,
) -> BatchResult:
    """Run a batch into ``out_dir``: one folder per run, then results.csv, plots/, index.html.

    Runs whose folder already holds a finished run of the same spec are reused, not rerun.
    ``jobs`` defaults to the CPUs available; ``timeout`` (local backend) kills a run that takes
    longer, in seconds. Failed runs are reported in the records and in results.csv; nothing
    here raises for them. ``window`` sets the windowed metrics of results.csv (``fctl.metrics``),
    ``metrics`` the results.csv columns the aggregate plots show. The batch folder is claimed
    (``fctl.results.outdir.claim``): a second batch into it is refused.
    """

    from fctl.results.outdir import claim

    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ParameterError("jobs", f"must be >= 1, got {jobs}")
    if retries < 0:
        raise ParameterError("retries", f"must be >= 0, got {retries}")
    if group < 1:
        raise ParameterError("group", f"must be >= 1, got {group}")
    if timeout is not None and not (timeout > 0 and math.isfinite(timeout)):
        raise ParameterError("timeout", f"must be a positive number of seconds, got {timeout}")
    out_dir = out_dir.resolve()
    with claim(out_dir):
        _check_layout(out_dir, specs)
        return _run_claimed(
            specs, out_dir, backend, jobs, address, retries, timeout, runner, progress, aggregate_plots,
            window, metrics, group,
        )  # fmt: skip


class BatchInterrupted(KeyboardInterrupt):
    """An interrupted batch (Ctrl-C, SIGTERM): its workers are stopped and its unfinished runs'
    ``.part`` files removed; ``str()`` says what was finished and how to resume."""

    def __init__(self, out_dir: Path, finished: Sequence[str], unfinished: Sequence[str]) -> None:
        self.finished, self.unfinished = tuple(finished), tuple(unfinished)
        shown = ", ".join(unfinished[:5]) + (", ..." if len(unfinished) > 5 else "")
        super().__init__(
            f"{out_dir}: interrupted: {len(finished)} of {len(finished) + len(unfinished)} runs "
            f"finished, {len(unfinished)} not ({shown}); run the same fctl batch command again "
            "to resume: the finished runs are reused, the others run again"
        )


def _interrupted(out_dir: Path, specs: Sequence[RunSpec]) -> BatchInterrupted:
    """After the executor stopped every worker: what is finished, with the unfinished runs'
    ``.part`` files removed (a rerun empties those folders anyway; left, they look like data)."""
    from fctl.results.outdir import FolderBusy, claim

    hashes: dict[str, str] = {}
    finished = [s.run_id for s in specs if reusable_record(out_dir, s, hashes) is not None]
    unfinished = [s.run_id for s in specs if s.run_id not in set(finished)]
    for run_id in unfinished:
        run_dir = out_dir / run_id
        if not run_dir.is_dir():
            continue
        # Only a folder no worker holds any more (a Ray task may still be stopping).
        with contextlib.suppress(FolderBusy), claim(run_dir, "the run's folder"):
            for part in run_dir.glob("*.part"):
                part.unlink(missing_ok=True)
    return BatchInterrupted(out_dir, finished, unfinished)


def _check_layout(out_dir: Path, specs: Sequence[RunSpec]) -> None:
    """Refuse, before any run, a batch folder whose end files could not be written (a
    hand-made ``results.csv`` folder) or a run folder that would leave ``out_dir``."""
    for name in ("results.csv", "index.html"):
        path = out_dir / name
        if path.exists() and not path.is_file():
            raise PathError(path, "is not a file; fctl batch writes its results here", hint="move it away")
    plots = out_dir / "plots"
    if plots.exists() and not plots.is_dir():
        raise PathError(plots, "is not a folder; fctl batch writes its aggregate plots here")
    for spec in specs:
        run_dir = out_dir / spec.run_id
        if not inside(run_dir, out_dir):
            raise PathError(run_dir, f"the run folder would lie outside {out_dir}")


def _run_claimed(
    specs: Sequence[RunSpec],
    out_dir: Path,
    backend: Backend,
    jobs: int,
    address: str | None,
    retries: int,
    timeout: float | None,
    runner: Runner,
    progress: Progress | None,
    aggregate_plots: bool,
    window: Window | None,
    metrics: Sequence[str] | None,
    group: int,
) -> BatchResult:
    from fctl.batch.gallery import write_gallery
    from fctl.batch.results import Measured, parameter_names, result_rows, write_results

    records: dict[str, RunRecord] = {}
    hashes: dict[str, str] = {}
    for spec in specs:
        reused = reusable_record(out_dir, spec, hashes)
        if reused is not None:
            records[spec.run_id] = reused
    todo = [s for s in specs if s.run_id not in records]
    measured = Measured(out_dir, window)
    if todo:
        from fctl.plot.kinds import plot_mode

        draws = any(plot_mode(s.plots) != "none" for s in todo)
        executor = make_executor(
            backend, out_dir, runner, min(jobs, len(todo)), address=address, timeout=timeout, draws=draws
        )
        # Only the mission runner's runs are stepped together; another runner (a test's) would
        # gain nothing from sharing a process and would take its group down with its crash.
        size = group if runner is mission_runner else 1
        try:
            records.update(execute(todo, executor, retries, progress, size, measured.note))
        except KeyboardInterrupt:
            raise _interrupted(out_dir, specs) from None
    ordered = tuple(records[s.run_id] for s in specs)
    rows = result_rows(specs, ordered, out_dir, window, measured.by_run)
    params = parameter_names(specs)
    results_csv = write_results(out_dir / "results.csv", rows, params)
    plots: tuple[Path, ...] = ()
    if aggregate_plots:
        from fctl.batch.plots import DEFAULT_METRICS, draw_aggregates

        plots = tuple(
            draw_aggregates(rows, params, out_dir / "plots", metrics or DEFAULT_METRICS)
        )
    if aggregate_plots:
        _write_views(out_dir, rows)
        _fill_thumbnails(out_dir, specs, ordered)
    index_html = write_gallery(out_dir, rows, params, plots)
    return BatchResult(out_dir, tuple(specs), ordered, results_csv, index_html, plots)
