"""The ``ray`` backend: every group of runs (``fctl.batch.grouped``) a Ray task, on a cluster (``--address``) or a local Ray.

Ray is optional (``pip install 'fctl[ray]'``) and imported only here, when the backend is used.
Each task calls the same ``execute_group`` as the local backend, so the same specs write the same
trajectory.csv and events.jsonl on either. Tasks write straight into the batch folder: on a
cluster of several machines ``--out`` must be a file system they all share.

Ray's own task retries are off (``max_retries=0``) so that ``--retries`` alone decides; a worker
that dies surfaces as a ``RayError`` from ``ray.get``, and becomes a failed record written here.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fctl.batch.grouped import execute_group
from fctl.batch.plan import RunSpec
from fctl.batch.worker import Runner, RunRecord, write_record
from fctl.errors import FctlError

INSTALL_HINT = "pip install 'fctl[ray]'"


def import_ray() -> Any:
    """The ``ray`` module, or an error that says how to install it."""
    try:
        import ray
    except ImportError as err:
        raise FctlError(f"the ray backend needs Ray ({err})", hint=INSTALL_HINT) from None
    return ray


class RayExecutor:
    """Runs specs as Ray tasks; see ``fctl.batch.scheduler.Executor``.

    Joins a Ray this process already initialised, connects to ``address`` when given (the
    cluster's size then decides the parallelism, not ``jobs``), or starts a local Ray with
    ``jobs`` CPUs; ``close`` shuts down only a Ray it started.
    """

    def __init__(
        self, out_root: Path, runner: Runner, jobs: int, address: str | None = None
    ) -> None:
        self._ray = ray = import_ray()
        self.out_root = out_root
        self.runner = runner
        # Ray queues tasks itself and knows the cluster's size: hand it every run at once.
        self.slots = sys.maxsize
        self._started = False
        if not ray.is_initialized():
            common = {"logging_level": logging.WARNING, "log_to_driver": False}
            if address:
                ray.init(address=address, **common)
            else:
                ray.init(num_cpus=jobs, include_dashboard=False, **common)
            self._started = True
        # How many tasks run at once: what a sweep is split into groups for.
        self.parallel = max(1, int(ray.cluster_resources().get("CPU", jobs))) if address else jobs
        self._task = ray.remote(num_cpus=1, max_retries=0)(execute_group)
        self._pending: dict[Any, tuple[tuple[RunSpec, ...], int]] = {}

    def submit_group(self, specs: Sequence[RunSpec], group: int) -> None:
        runs = tuple(specs)
        self._pending[self._task.remote(runs, self.out_root, self.runner, group=group)] = (runs, group)

    def wait(self, timeout: float) -> list[RunRecord]:
        """Records of the tasks that ended, waiting up to ``timeout`` s for the first one."""
        ray = self._ray
        refs = list(self._pending)
        ready, rest = ray.wait(refs, num_returns=1, timeout=timeout)
        if ready and rest:
            more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            ready += more
        records = []
        for ref in ready:
            runs, group = self._pending.pop(ref)
            try:
                records += ray.get(ref)
            except ray.exceptions.RayError as err:
                detail = str(err).strip().splitlines()
                reason = f"worker died: {type(err).__name__}" + (f": {detail[0]}" if detail else "")
                for spec in runs:  # as on the local backend: a group that died fails every run
                    record = RunRecord(
                        spec.run_id, "failed", reason, retryable=True, group=group, group_size=len(runs)
                    )
                    write_record(self.out_root / spec.run_id, spec, record)
                    records.append(record)
        return records

    def close(self) -> None:
        ray = self._ray
        for ref in self._pending:
            ray.cancel(ref, force=True)
        self._pending.clear()
        if self._started:
            ray.shutdown()
