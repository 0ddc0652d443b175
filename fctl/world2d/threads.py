"""How many threads share a large compiled ray cast, and the pool that runs them.

A swarm's tick is mostly its ray cast, and every ray's first hit is computed on its own, so
the rays can be split into chunks cast at once on several cores, each into its own slice of
the results: the same bits as one call, in less wall time. (numba's own ``parallel=True``
was tried and woke its worker threads at every call, ~8 ms a call on a shared 2-core machine:
``fctl.world2d.compiled``.) A plain thread pool hands a chunk over in tens of microseconds.

``FCTL_CAST_THREADS`` sets the count; unset, ``OMP_NUM_THREADS`` does (a batch worker, one run
per core, has it at 1: ``fctl.batch.preload``), else the cores this process may use, at most
``MAX_THREADS``. The pool is made on first use in each process (a forked worker makes its own).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from functools import lru_cache
from typing import Any

MAX_THREADS = 8
_pool: tuple[int, int, ThreadPoolExecutor] | None = None  # (the process it was made in, its workers, the pool)


def count() -> int:
    """The threads a large cast may use here (1: none besides the caller's)."""
    for var in ("FCTL_CAST_THREADS", "OMP_NUM_THREADS"):
        text = os.environ.get(var, "").strip()
        if text:
            try:
                return max(1, min(int(text), MAX_THREADS))
            except ValueError:
                return 1  # a value that is no count: the safe choice, one thread
    return _cores(os.getpid())


@lru_cache(maxsize=4)
def _cores(pid: int) -> int:
    """The cores process ``pid`` (this one) may use, at most MAX_THREADS: asked once a process."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, min(cores, MAX_THREADS))


def chunks(total: int, least: int, align: int = 1) -> list[tuple[int, int]]:
    """``total`` items as contiguous (start, stop) chunks of at least ``least`` each, one per
    thread at most, each but the last a multiple of ``align`` long (a bundle of rays cast
    together stays whole): [(0, total)] when they are too few to share."""
    if total < 2 * least:  # too few to share whatever the thread count: a small team's every cast
        return [(0, total)]
    parts = max(1, min(count(), total // max(least, 1)))
    bounds = [total * k // parts // align * align for k in range(parts)] + [total]
    return [(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def run(fn: Callable[..., Any], first: Sequence[Any], rest: Sequence[Sequence[Any]]) -> None:
    """``fn(*args)`` for each of ``rest`` on the pool while this thread runs ``fn(*first)``;
    returns when all are done, raising the first error."""
    pool = _executor(len(rest))
    pending: list[Future[Any]] = [pool.submit(fn, *args) for args in rest]
    try:
        fn(*first)
    finally:
        for job in pending:
            job.result()


def _executor(workers: int) -> ThreadPoolExecutor:
    global _pool
    pid = os.getpid()
    if _pool is None or _pool[0] != pid or _pool[1] < workers:
        size = max(workers, count() - 1)
        _pool = (pid, size, ThreadPoolExecutor(max_workers=size, thread_name_prefix="fctl-cast"))
    return _pool[2]
