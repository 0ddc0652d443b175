"""Imported by the local backend's fork server: what every run needs, loaded once.

The modules a run imports (with one BLAS thread per run) and the mission grammar's parser
(building it takes a quarter of a second, longer than a short run's simulation), so that each
run's process, forked from the server, starts with them ready; with numba installed, also the
compiled twins of the tick (``fctl.fast``), loaded by half a second of the warm-up mission. Nothing
is left running to make the server unsafe to fork from: that warm-up's PyBullet client is DIRECT
(in-process, no thread) and disconnected before the first fork. What fails here is skipped: the
run that needs it fails with the error, in its own folder, instead of the fork server dying and
taking every run with it. Plotting is ``fctl.batch.preload_plots``, loaded only by the server of a
batch whose runs draw (half a second of matplotlib that a ``--no-plots`` batch would wait for).
"""

from __future__ import annotations

import ctypes
import dataclasses
import gc
import importlib
import os
import sys
from collections.abc import Callable

# One run per core: a run's BLAS threads (OpenBLAS, MKL, OpenMP) and its native ray cast's
# (fctl.world2d.threads) would only compete with the
# other runs for the cores, busy-waiting as they do. The libraries read these when numpy loads,
# so they are set before it does; a value the user exported wins. Ray does the same for its
# workers, which also keeps the two backends' arithmetic alike.
THREAD_LIMITS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "FCTL_CAST_THREADS")

MODULES = (
    "numpy",
    "pybullet",
    "yaml",
    "fctl.run",
    "fctl.batch.worker",
    "fctl.dsl",
    "fctl.expect",
    "fctl.sim.backend",
    "fctl.sim.build",
    "fctl.sim.dynamics",
    "fctl.sim.loop",
)
# Compiled once for its side effects: the parser and whatever the compiler caches.
WARM_UP_MISSION = "parallel d0=0.8 until obstacle then serial d0=0.8\n"


def quietly(action: Callable[[], None]) -> None:
    # PyBullet prints its build time from C on import; the fork server shares the batch's
    # terminal, where the progress bar is. C's stdio buffers are flushed before fds 1 and 2
    # come back, or the text would follow them there.
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    try:
        action()
    finally:
        ctypes.CDLL(None).fflush(None)
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _warm_up_tick() -> None:
    """A few ticks of the warm-up mission, so the compiled twins a run calls are loaded."""
    from fctl.dsl import compile_text
    from fctl.engine.simulation import Simulation

    sc = compile_text(WARM_UP_MISSION, "<fork server warm-up>").scenario
    Simulation(dataclasses.replace(sc, duration=0.5), keep_arrays=False).run()


def import_each(modules: tuple[str, ...]) -> None:
    """Import each of ``modules``; one that fails is skipped (see the module docstring)."""
    for name in modules:
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001, S110 - see the module docstring
            pass


def freeze() -> None:
    """What the server holds now is never garbage: frozen, no run's collector walks it. A full
    collection in a run would otherwise traverse every preloaded object (~0.1 s) and touch
    its pages, copying them out of the server's (fork's copy-on-write)."""
    gc.collect()
    gc.freeze()


def _preload() -> None:
    for var in THREAD_LIMITS:
        os.environ.setdefault(var, "1")
    import_each(MODULES)
    try:
        from fctl.dsl import compile_text

        compile_text(WARM_UP_MISSION, "<fork server warm-up>")
    except Exception:  # noqa: BLE001, S110 - see the module docstring
        pass
    try:
        from fctl import fast

        fast.activate()  # a worker runs many runs: numba's start-up is paid once, here
        if fast.ON:
            _warm_up_tick()
    except Exception:  # noqa: BLE001, S110 - see the module docstring
        pass
    freeze()


quietly(_preload)
