"""Several runs of a batch in one process, stepped in lockstep (``fctl.engine.group``).

``execute_group`` is ``execute_run`` for a group of specs of one mission: each run still gets
its own folder, claimed and emptied first, its own ``run.json`` and its own outcome, and its
files are byte-identical to the same run made alone (``tests/batch/test_grouped.py``). What the
runs share is the process, the imports and the tick loop.

Failure isolation, run by run: a mission or option error fails that run before the group
starts; a user's law that raises ends that run (complete: false, its outputs kept) while the
others go on; an unexpected exception fails that run with its ``traceback.txt``. A group that
dies or times out as a whole loses the runs it had not finished; the backend writes their failed
records, and a retry runs each of them alone (``fctl.batch.scheduler``).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from fctl.batch.plan import RunSpec
from fctl.batch.worker import (
    LOG,
    Runner,
    RunRecord,
    classify,
    empty_folder,
    execute_run,
    mission_runner,
    redirect_output,
    write_record,
)
from fctl.errors import FctlError


def group_key(spec: RunSpec) -> tuple[Any, ...]:
    """Runs with equal keys may share a group: one mission file under the same run options."""
    return (str(spec.mission), spec.mission_sha256, spec.dynamics, spec.duration, spec.plots)


def execute_group(
    specs: Sequence[RunSpec],
    out_root: Path,
    runner: Runner = mission_runner,
    *,
    log: bool = False,
    group: int = -1,
) -> list[RunRecord]:
    """Run ``specs`` together and write each one's ``run.json``; never raises for a run.

    A runner other than the default (a test's) has no simulations to step together: its runs
    are made one after the other in this process. ``log`` sends this process's output to the
    first run's ``worker.log``. ``group`` is the group's number in its batch (for results.csv).
    """
    size = len(specs)
    if runner is not mission_runner or size == 1:
        out = []
        for spec in specs:
            record = execute_run(spec, out_root, runner, log=log and size == 1)
            out.append(_grouped(out_root, spec, record, group, size))
        return out
    records: dict[int, RunRecord] = {}
    with ExitStack() as stack:
        claimed = _claim_all(specs, out_root, stack, records, group)
        if log and claimed:
            redirect_output(out_root / specs[claimed[0]].run_id / LOG)
        _run_claimed(specs, out_root, claimed, records, group)
    return [records[i] for i in range(size)]


def _grouped(out_root: Path, spec: RunSpec, record: RunRecord, group: int, size: int) -> RunRecord:
    from dataclasses import replace

    record = replace(record, group=group, group_size=size)
    if size > 1 or group >= 0:
        _patch_record(out_root / spec.run_id, record)
    return record


def _patch_record(run_dir: Path, record: RunRecord) -> None:
    """Add the group to a run.json ``execute_run`` wrote (the record itself is unchanged)."""
    from fctl.results.files import try_read_json
    from fctl.results.record import write_json

    data = try_read_json(run_dir / "run.json")
    if data is not None:
        data["group"], data["group_size"] = record.group, record.group_size
        write_json(run_dir / "run.json", data)


def _claim_all(
    specs: Sequence[RunSpec], out_root: Path, stack: ExitStack, records: dict[int, RunRecord], group: int
) -> list[int]:
    from fctl.results.outdir import FolderBusy, claim

    claimed = []
    for i, spec in enumerate(specs):
        run_dir = out_root / spec.run_id
        try:
            stack.enter_context(claim(run_dir, "the run's folder"))
        except FctlError as err:
            # As execute_run: a folder another process still writes is left alone.
            records[i] = RunRecord(
                spec.run_id, "failed", str(err), retryable=isinstance(err, FolderBusy),
                group=group, group_size=len(specs),
            )  # fmt: skip
            continue
        empty_folder(run_dir)
        claimed.append(i)
    return claimed


def _run_claimed(
    specs: Sequence[RunSpec], out_root: Path, claimed: list[int], records: dict[int, RunRecord], group: int
) -> None:
    from fctl import fast
    from fctl.dsl.parse import reuse_parses
    from fctl.engine.group import SimulationGroup
    from fctl.engine.simulation import Simulation
    from fctl.provenance import summary_extra
    from fctl.run import RunOptions, RunOutcome, prepare_scenario

    size = len(specs)
    start = time.perf_counter()
    # A group is many runs in one process (a Ray task's, too): numba's start-up is paid once for
    # all of them, so auto uses the twins (fctl.fast) as a batch worker does.
    fast.activate(None)
    members: list[int] = []
    sims: list[Simulation] = []
    prepared: dict[int, tuple[Any, RunOptions, dict[str, str]]] = {}
    outcomes: dict[int, RunOutcome | BaseException] = {}
    # One mission text for the whole group: parsed once, each run's overrides applied to it.
    with reuse_parses():
        for i in claimed:
            spec = specs[i]
            run_dir = out_root / spec.run_id
            options = RunOptions(
                out_dir=run_dir, overrides=spec.parameters, seed=spec.seed, dynamics=spec.dynamics,
                duration=spec.duration, plots=spec.plots,
            )  # fmt: skip
            try:
                compiled, scenario = prepare_scenario(spec.mission, options)
                extra = summary_extra(spec.mission, compiled, scenario)
                sims.append(Simulation(scenario, out_dir=run_dir, keep_arrays=False, extra_summary=extra))
            except FctlError as err:
                outcomes[i] = RunOutcome("usage_error", None, {}, str(err))
                continue
            except Exception as err:  # noqa: BLE001 - a bug in one run must not take the group down
                outcomes[i] = err
                (run_dir / "traceback.txt").write_text(traceback.format_exc())
                continue
            members.append(i)
            prepared[i] = (compiled, options, dict(extra["inputs"]))
    engine = SimulationGroup(sims)
    for i, result in zip(members, engine.run(), strict=True):
        outcomes[i] = _outcome(result, prepared[i][0], prepared[i][1])
    # Each run's share of the group's time: the group ran them all at once.
    share = (time.perf_counter() - start) / max(size, 1)
    for i in claimed:
        spec, outcome = specs[i], outcomes[i]
        run_dir = out_root / spec.run_id
        inputs = prepared[i][2] if i in prepared else {}
        if isinstance(outcome, BaseException):
            if not (run_dir / "traceback.txt").exists():
                text = "".join(traceback.format_exception(outcome))
                (run_dir / "traceback.txt").write_text(text)
            reason = f"{type(outcome).__name__}: {outcome}".splitlines()[0]
            record = RunRecord(spec.run_id, "failed", reason, share, retryable=True)
        else:
            record = classify(spec.run_id, outcome, share)
        from dataclasses import replace

        record = replace(record, group=group, group_size=size)
        records[i] = record
        write_record(run_dir, spec, record, inputs, {"group_tick": engine.tick} if i in prepared else None)


def _outcome(result: Any, compiled: Any, options: Any) -> Any:
    """A member's ``Results`` or exception as ``run_mission`` reports it (``fctl.run``)."""
    from fctl.engine.kernel import UserCodeError
    from fctl.engine.results import Interrupted, Results
    from fctl.run import (
        RunOutcome,
        conclude_run,
        interrupted_outcome,
        user_code_outcome,
        write_failed_outcome,
    )

    out_dir = options.out_dir
    if isinstance(result, Results):
        try:
            return conclude_run(compiled, out_dir, options, result.summary)
        except Exception as err:  # noqa: BLE001
            return err
    if isinstance(result, Interrupted):
        return interrupted_outcome(out_dir, result)
    if isinstance(result, OSError):
        return write_failed_outcome(out_dir, result)
    if isinstance(result, UserCodeError):
        return user_code_outcome(out_dir, result)
    if isinstance(result, FctlError):
        return RunOutcome("usage_error", None, {}, str(result))
    return result
