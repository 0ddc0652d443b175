"""``fctl twins``: build the compiled twins ahead of time, or say which form a run would use."""

from __future__ import annotations

import argparse
import os
import time

from fctl.cli.status import EXIT_FAILED, EXIT_OK, err


def cmd_twins(a: argparse.Namespace) -> int:
    from fctl.fast import ahead

    if a.action == "status":
        print(_status())
        return EXIT_OK
    started = time.perf_counter()
    try:
        where = ahead.build(force=a.force)
    except ahead.BuildError as e:
        err(f"fctl twins build: {e}")
        return EXIT_FAILED
    print(f"{where} ({len(ahead.SIGNATURES)} kernels, {time.perf_counter() - started:.1f} s)")
    return EXIT_OK


def _status() -> str:
    import importlib.util

    from fctl.fast import ahead

    if ahead.built():
        kernel = os.environ.get("FCTL_KERNEL", "auto").strip().lower() or "auto"
        if kernel == "numpy" or os.environ.get("FCTL_TWINS", "").strip().lower() == "jit":
            return f"built ahead of time: {ahead.path()} (unused while FCTL_KERNEL=numpy or FCTL_TWINS=jit)"
        return f"built ahead of time: {ahead.path()} (every run starts the twins without numba)"
    if importlib.util.find_spec("numba") is None:
        return "not built; numba is not installed, so runs take the numpy path (pip install 'fctl[fast]', then fctl twins build)"
    return f"not built for this source and machine ({ahead.path()}); long runs and batches jit the twins with numba (fctl twins build)"
