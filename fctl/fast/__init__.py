"""Compiled twins of the tick's hot numpy functions: numba, the optional ``fast`` extra.

A 4-robot tick is a few hundred numpy calls on arrays of four numbers, and each call costs
more than its arithmetic: the interpreter, not the maths, is most of a small team's tick
(bench/README.md, "Fixed cost of a tick"). A twin does one function's arithmetic in one compiled
loop over robots.

Every twin computes what its numpy original computes **bit for bit**: the same IEEE operations
in the same order, element by element, with no fast-math. Where numpy's own implementation of
a function differs from the C library's (on AVX-512 machines numpy's arctan2, exp, log and
arcsin are SIMD code that can differ in the last bit), that function stays in numpy, called
between two compiled halves; sin, cos, hypot, sqrt, fmod and the arithmetic agree with the C
library numba compiles to, which the module checks on this machine when it loads
(``numba_twins.agrees_with_numpy``: where it fails, the twins are not used). tests/fast/test_twins.py
checks each twin against its original, tests/fast/test_kernel_agreement.py whole missions, byte
for byte. So installing numba changes how
long a run takes, never what it computes, and the choice below is not part of a run's options.

``FCTL_KERNEL`` picks the path; the engine asks ``activate`` each time it builds a simulation,
so commands that simulate nothing never import numba:

- ``auto`` (the default): the twins where numba can be imported and they pay for their start-up.
  Importing numba and loading the compiled code costs ~0.5 s a process; the twins save
  0.2-0.5 ms a tick of per-call overhead, the same for any team, and ~0.5 us a robot-tick of
  arithmetic, so a run alone gains only past a few thousand ticks or a million robot-ticks: a
  run of at least ``AUTO_MIN_TICKS`` ticks or ``AUTO_MIN_ROBOT_TICKS`` robot-ticks,
  every run of a batch (the local fork server loads them once, ``fctl.batch.preload``; a group
  of runs, local or on Ray, loads them for all of its runs), and every later run of a process
  that has loaded them; every run, where they are built ahead of time (below); numpy otherwise;
- ``numpy``: the reference path, always;
- ``numba``: the twins, and a clear error if numba is missing.

The twins come in two forms, the same code and the same numbers (``fctl.fast.compiler``):

- built ahead of time (``fctl twins build``, ``fctl.fast.ahead``): an extension module cached for
  this source and machine, which starts in a few milliseconds without importing numba, so
  ``auto`` runs every run on the twins, a short one alone included;
- jitted by numba at their first call (and cached on disk), where there is no such build.

``FCTL_TWINS=jit`` or ``=ahead`` insists on one (``ahead`` with no build: as if numba were
missing); unset, a process takes the build where there is one. A process keeps the form it
loaded first.

``use("numpy")`` / ``use("numba")`` switch in-process (the agreement tests run both paths in
one process). Code on the hot path asks ``fast.ON`` and calls ``fast.twins.<name>``.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

from fctl.errors import FctlError
from fctl.fast import compiler

ON = False  # the twins are in use
twins: ModuleType | None = None  # fctl.fast.numba_twins once imported
FORM = ""  # how the loaded twins were compiled: "ahead" (fctl.fast.ahead) or "jit"
KINDS = ("auto", "numpy", "numba")
FORMS = ("", "jit", "ahead")  # FCTL_TWINS: "" takes a build where there is one
AUTO_MIN_TICKS = 5_000  # control ticks from which auto loads numba for a run alone (250 s at 20 Hz)
# Robot-ticks from which it does too: a big team's fans and sensing save ~0.5 us a robot-tick on
# the twins (10,000 robots: ~5.5 ms a tick, bench/README.md "Swarm scaling"), which pays for the
# load in about a million.
AUTO_MIN_ROBOT_TICKS = 1_000_000
_forced: str | None = None  # the path use() chose, which activate() then leaves alone


class KernelError(FctlError):
    """FCTL_KERNEL names a path this installation cannot run."""


UNAVAILABLE = ""  # why the twins cannot be used here, once _load() has failed


def _wanted_form() -> str:
    form = os.environ.get("FCTL_TWINS", "").strip().lower()
    if form not in FORMS:
        raise KernelError(f"FCTL_TWINS={form!r}: expected jit or ahead (or unset)")
    return form


def _ahead_ready() -> bool:
    """Whether the twins would load from a build, without numba's start-up."""
    if FORM:
        return FORM == "ahead"
    if _wanted_form() == "jit":
        return False
    from fctl.fast import ahead

    return ahead.built()


def _load(jit: bool = True) -> ModuleType | None:
    """The twins, loaded once; ``jit`` False: only from a build (a short run, for which numba's
    start-up would cost more than the twins save), else None and nothing decided yet."""
    global twins, UNAVAILABLE, FORM
    if twins is None and not UNAVAILABLE:
        form = _wanted_form()
        built = None
        if "fctl.fast.numba_twins" in sys.modules and compiler.AHEAD is None:
            # imported directly (a test's or a user's import), so jitted: this process keeps that
            if form == "ahead":
                UNAVAILABLE = "FCTL_TWINS=ahead, but this process imported the jitted twins before"
                return None
            form = "jit"
        if form != "jit":
            from fctl.fast import ahead

            built = ahead.load()
            if built is None and form == "ahead":
                UNAVAILABLE = f"FCTL_TWINS=ahead, but the twins are not built for this source and machine ({ahead.path()}: fctl twins build)"
                return None
            if built is None and not jit:
                return None
        compiler.AHEAD = built  # the twins' modules take their kernels from it as they load
        try:
            # the twins' modules import numba unless they load from the build: only when asked for
            module = importlib.import_module("fctl.fast.numba_twins")
            importlib.import_module("fctl.fast.decide")
            importlib.import_module("fctl.fast.guards")
        except ImportError:
            UNAVAILABLE = "numba cannot be imported (pip install 'fctl[fast]')"
            return None
        if not module.agrees_with_numpy():
            UNAVAILABLE = (
                "this machine's numpy computes sin, cos, hypot, sqrt or fmod differently from the C "
                "library numba calls, so the twins would not reproduce the numpy path bit for bit"
            )
            return None
        twins, FORM = module, ("ahead" if built is not None else "jit")
    return twins


def load() -> ModuleType | None:
    """The twins' module (``fctl.fast.numba_twins``) in the form this process uses, loaded
    if it was not; None where they cannot be used here (``UNAVAILABLE`` says why)."""
    return _load()


def use(kind: str) -> None:
    """Run the tick on ``kind``'s path from now on (``auto``, ``numpy`` or ``numba``)."""
    global ON, _forced
    if kind not in KINDS:
        raise KernelError(f"FCTL_KERNEL={kind!r}: expected one of {', '.join(KINDS)}")
    _forced = kind
    if kind == "numpy":
        ON = False
        return
    loaded = _load()
    if loaded is None and kind == "numba":
        raise KernelError(f"FCTL_KERNEL=numba, but {UNAVAILABLE}")
    ON = loaded is not None


@contextmanager
def using(kind: str) -> Iterator[None]:
    """``use(kind)`` for a block, then back to what was in force before (``activate``'s choice
    included)."""
    global ON, _forced
    before = ON, _forced
    use(kind)
    try:
        yield
    finally:
        ON, _forced = before


def activate(ticks: int | None = None, robots: int = 1) -> None:
    """Choose the path for a run of ``ticks`` control ticks of ``robots`` robots (None: a batch
    worker or a group, which runs many) from ``FCTL_KERNEL``; see the module docstring for ``auto``."""
    global ON
    kind = os.environ.get("FCTL_KERNEL", "auto").strip().lower() or "auto"
    if _forced is not None:  # use() chose for this process (tests, benchmarks)
        return
    if kind != "auto":
        use(kind)  # a bad value raises KernelError, a located CLI error, before anything is written
        return
    if twins is not None or ticks is None or ticks >= AUTO_MIN_TICKS or ticks * robots >= AUTO_MIN_ROBOT_TICKS:
        ON = _load() is not None
    elif _ahead_ready():  # a build starts in a few ms: a short run takes it too, never the jit
        ON = _load(jit=False) is not None
    else:
        ON = False


def check_environment() -> None:
    """Raise KernelError now if FCTL_KERNEL names a path this installation cannot run."""
    kind = os.environ.get("FCTL_KERNEL", "auto").strip().lower() or "auto"
    if kind not in KINDS:
        raise KernelError(f"FCTL_KERNEL={kind!r}: expected one of {', '.join(KINDS)}")
    _wanted_form()
    if kind == "numba" and _load() is None:
        raise KernelError(f"FCTL_KERNEL=numba, but {UNAVAILABLE}")


def describe() -> str:
    """The path in use: ``numba 0.60.0 (jit)``, ``numba 0.60.0 (built ahead of time)`` or ``numpy``."""
    if not ON:
        return "numpy"
    import importlib.metadata

    how = "built ahead of time" if FORM == "ahead" else "jit"
    return f"numba {importlib.metadata.version('numba')} ({how})"
