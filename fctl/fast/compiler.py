"""How the twins' kernels become machine code: numba's jit, or an extension built ahead of time.

The twins' modules (``numba_twins``, ``decide``, ``guards``) decorate every kernel with ``jit``
from here. Normally that is numba's ``njit``: compiled at a kernel's first call and cached on
disk, which costs a process ~0.5 s of numba's start-up before the first tick. When
``fctl.fast`` has found an extension built ahead of time from this very source for this
machine (``fctl.fast.ahead``), it sets ``AHEAD`` before those modules load; ``jit`` then
returns the extension's compiled kernel, and numba is never imported.

A function the extension does not export is a helper that only compiled code calls (numba
compiled it into its callers when the extension was built). It stays the plain Python
function, which nothing on that path calls: tests/fast/test_ahead.py checks that every kernel
Python code calls is exported.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import Any

AHEAD: ModuleType | None = None  # the extension the twins' modules took their kernels from


def export_name(module: str, name: str) -> str:
    """The name a kernel has in the extension: ``numba_twins._wrap_array`` is
    ``numba_twins___wrap_array`` (the three modules share one extension)."""
    return f"{module.rsplit('.', 1)[-1]}__{name}"


def jit(fn: Callable[..., Any]) -> Any:
    """numba's ``njit(cache=True, nogil=True)`` of ``fn``, or its build in ``AHEAD``."""
    if AHEAD is None:
        from numba import njit

        return njit(cache=True, nogil=True)(fn)
    return getattr(AHEAD, export_name(fn.__module__, fn.__name__), fn)
