"""Batches: a mission over the cartesian product of parameter values and seeds, each run in its
own process (``local``) or as a Ray task (``ray``), resumable, with results.csv, aggregate plots
and an index.html gallery.

Typical use::

    from fctl.batch import parse_seeds, plan_batch, run_batch
    specs = plan_batch([Path("missions/fig7.mission")], {"alpha_s": ("0.2", "0.4")}, parse_seeds("0..3"))
    result = run_batch(specs, Path("runs/sweep"), jobs=2, retries=1)
    result.count("failed"), result.results_csv, result.index_html

The batch folder holds ``<mission>/<parameters>__seed=<n>/`` per run (the run directory of
``fctl run``, docs/architecture.md, plus ``run.json``: the spec and the outcome, what a rerun
compares; ``worker.log`` on the local backend; ``traceback.txt`` when the runner raised), then
``results.csv``, ``plots/`` (aggregates) and ``index.html``.
Importing this package loads neither PyBullet, matplotlib nor Ray.
"""

from __future__ import annotations

from fctl.batch.plan import RunSpec, parse_seeds, parse_sweeps, plan_batch
from fctl.batch.scheduler import BatchResult, Executor, run_batch
from fctl.batch.worker import Runner, RunRecord, execute_run, mission_runner

__all__ = [
    "BatchResult",
    "Executor",
    "RunRecord",
    "RunSpec",
    "Runner",
    "execute_run",
    "mission_runner",
    "parse_seeds",
    "parse_sweeps",
    "plan_batch",
    "run_batch",
]
