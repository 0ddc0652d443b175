"""The ``local`` backend: every group of runs in a process of its own, at most ``jobs`` at a time.

A group (``fctl.batch.grouped``) is one run or several runs of one mission stepped together;
``--group 1`` gives every run its own process, as before groups existed.

Processes come from the ``forkserver`` context where the platform has one (else ``spawn``),
never from a plain ``fork`` of this process: a PyBullet client must not be forked mid-use, and
the batch's own process may hold one. The fork server imports numpy, PyBullet and fctl and
builds the mission parser once (``fctl.batch.preload``); each run is then a cheap fork of that
clean server, so a run's process costs milliseconds, not the second a fresh interpreter takes.

One process per run makes failure detection plain: the process's exit code. A worker that
exits 0 wrote its ``run.json``; one that died (SIGKILL, segfault, out of memory) or outlived
``timeout`` gets a failed record written here, with the reason, and the batch goes on.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from multiprocessing.process import BaseProcess
from pathlib import Path

from fctl.batch.grouped import execute_group
from fctl.batch.plan import RunSpec
from fctl.batch.worker import (
    LOG,
    Runner,
    RunRecord,
    describe_exit,
    read_record,
    write_record,
)

# The fork server imports this once (it imports the heavy modules a run needs), so that every
# run's process starts with them loaded; and PLOT_PRELOAD where a run of the batch draws.
PRELOAD = ("fctl.batch.preload",)
PLOT_PRELOAD = ("fctl.batch.preload_plots",)


@dataclass(frozen=True)
class _Live:
    process: BaseProcess
    specs: tuple[RunSpec, ...]
    group: int
    started: float


def _context(draws: bool = True) -> multiprocessing.context.ForkServerContext | multiprocessing.context.SpawnContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx: multiprocessing.context.ForkServerContext = multiprocessing.get_context("forkserver")
        # Only takes effect before the (per-interpreter) fork server starts; later batches reuse
        # it (a drawing batch after a --no-plots one in the same process imports matplotlib in
        # each of its workers: slower, the same figures).
        ctx.set_forkserver_preload(list(PRELOAD + PLOT_PRELOAD if draws else PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")


def _child(
    specs: tuple[RunSpec, ...],
    group: int,
    out_root: Path,
    runner: Runner,
    alive: multiprocessing.connection.Connection,
) -> None:
    threading.Thread(target=_die_with_batch, args=(alive,), daemon=True).start()
    execute_group(specs, out_root, runner, log=True, group=group)


def _die_with_batch(alive: multiprocessing.connection.Connection) -> None:
    """Kill this worker once the batch process is gone.

    The batch holds the only write end of ``alive``; the kernel closes it when the batch dies,
    even by SIGKILL, and the read here then ends. A worker left running would go on writing
    into a folder that a rerun of the batch is already emptying and writing again.
    """
    try:
        alive.recv()
    except (EOFError, OSError):
        pass
    os.kill(os.getpid(), signal.SIGKILL)


class LocalExecutor:
    """Runs specs in worker processes on this machine; see ``fctl.batch.scheduler.Executor``.
    ``draws``: some run of the batch draws figures (its fork server preloads plotting too)."""

    def __init__(
        self, out_root: Path, runner: Runner, jobs: int, timeout: float | None = None, draws: bool = True
    ) -> None:
        self.out_root = out_root
        self.runner = runner
        self.slots = jobs
        self.parallel = jobs
        self.timeout = timeout
        self._ctx = _context(draws)
        self._live: dict[int, _Live] = {}  # by the process's sentinel
        self._timed_out: set[int] = set()
        # Nothing is ever sent: the pipe only tells the workers that the batch is alive.
        self._alive, self._alive_w = self._ctx.Pipe(duplex=False)

    def submit_group(self, specs: Sequence[RunSpec], group: int) -> None:
        runs = tuple(specs)
        process = self._ctx.Process(
            target=_child,
            args=(runs, group, self.out_root, self.runner, self._alive),
            name=f"fctl-batch {runs[0].run_id}" + (f" +{len(runs) - 1}" if len(runs) > 1 else ""),
            daemon=True,  # dies with the batch instead of running on unattended
        )
        process.start()
        self._live[process.sentinel] = _Live(process, runs, group, time.monotonic())

    def wait(self, timeout: float) -> list[RunRecord]:
        """Records of the runs that ended, waiting up to ``timeout`` s for the first one."""
        self._kill_overdue()
        ready = set(multiprocessing.connection.wait(list(self._live), timeout))
        records = []
        for sentinel in [s for s in self._live if s in ready]:
            live = self._live.pop(sentinel)
            live.process.join()
            records += self._records(live, sentinel in self._timed_out)
            self._timed_out.discard(sentinel)
        return records

    def _kill_overdue(self) -> None:
        if self.timeout is None:
            return
        now = time.monotonic()
        for sentinel, live in self._live.items():
            # --timeout is per run: a group of k runs (made together, so sooner) gets k times it.
            if sentinel not in self._timed_out and now - live.started > self.timeout * len(live.specs):
                live.process.kill()
                self._timed_out.add(sentinel)

    def _records(self, live: _Live, timed_out: bool) -> list[RunRecord]:
        code = live.process.exitcode
        size = len(live.specs)
        # A group's output goes to its first run's worker.log.
        last = _last_line(self.out_root / live.specs[0].run_id / LOG)
        out = []
        for spec in live.specs:
            run_dir = self.out_root / spec.run_id
            if code == 0 and not timed_out:
                record = read_record(run_dir)
                if record is not None:
                    out.append(replace(record, group=live.group, group_size=size))
                    continue
            if timed_out and self.timeout is not None:
                reason = f"timed out after {self.timeout * size:g} s"
                if size > 1:
                    reason += f" (a group of {size} runs)"
            else:
                reason = describe_exit(code)
                if last:
                    reason += f" ({last})"
            record = RunRecord(
                spec.run_id, "failed", reason, time.monotonic() - live.started, retryable=True,
                group=live.group, group_size=size,
            )  # fmt: skip
            write_record(run_dir, spec, record)
            out.append(record)
        return out

    def close(self) -> None:
        """Stop every run still going (an interrupt or an error in the batch itself)."""
        for live in self._live.values():
            live.process.terminate()
        for live in self._live.values():
            live.process.join(5.0)
            if live.process.is_alive():
                live.process.kill()
                live.process.join()
        self._live.clear()
        self._alive.close()
        self._alive_w.close()


def _last_line(path: Path) -> str:
    """The last non-empty line a dead worker wrote: often the one that says why it died."""
    try:
        lines = path.read_text(errors="replace").strip().splitlines()
    except OSError:
        return ""
    return lines[-1].strip()[:200] if lines else ""
