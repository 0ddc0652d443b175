"""The twins built ahead of time: one extension module, so a run starts them without numba.

numba's jit costs a process ~0.5 s before its first tick (importing numba, then loading each
kernel's cached machine code), more than a short run lasts, so ``auto`` keeps a short run on
numpy. ``fctl twins build`` compiles the same kernels once, with numba's ahead-of-time compiler
(``numba.pycc``, deprecated by numba but still shipped), into a plain extension module that
imports in a few milliseconds without numba. It is the same source compiled by the same numba, with each kernel's argument types
fixed (``SIGNATURES``) instead of inferred at the first call, for the architecture's generic
CPU, without fast-math: the same IEEE operations in the same order, so the same numbers
(tests/fast/test_ahead.py runs every shipped mission on it against the numpy path, byte for
byte).

The extension is a cache. It lives in ``FCTL_CACHE_DIR`` (default ``$XDG_CACHE_HOME/fctl`` or
``~/.cache/fctl``), under ``twins/``, named by a hash of everything it was built from: the
twins' source files, numba's, llvmlite's, numpy's and Python's versions and the machine's
architecture. A change to any of them names another file, so a stale build is never loaded:
the twins fall back to the jit until it is built again. A build is written to a temporary
file in that folder and renamed into place, so an interrupted build leaves nothing half-written.

Arrays are declared with any layout (``f8[:]``, not ``f8[::1]``): a compiled kernel indexes
through the strides it is given, so a column or a slice is read correctly, as under the jit.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from fctl.errors import FctlError
from fctl.fast.compiler import export_name

ROOT = Path(__file__).resolve().parent.parent  # the fctl package
# The files whose text the extension is built from (and so is named by): the twins' modules and
# the numba-free ones whose constants they compile in.
SOURCES = (
    "fast/numba_twins.py", "fast/decide.py", "fast/guards.py", "fast/compiler.py", "fast/ahead.py", "fast/layout.py",
    "automaton/compiled.py", "controllers/compiled.py", "controllers/saturate.py",
)  # fmt: skip
BUILT_WITH = ("numba", "llvmlite")  # and numpy, by its version
SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]  # this interpreter's: .cpython-311-x86_64-linux-gnu.so

# Every kernel Python code calls, with the types it is built for: arrays of float64 (f8),
# int64 (i8) or bool (b1) of any layout, scalars of those. (Helpers only compiled code calls
# are compiled into their callers.)
SIGNATURES: dict[str, str] = {
    "decide._command": "void(i8[:], b1[:, :], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:, :], f8[:, :], f8[:, :], f8, f8, f8[:], f8[:], f8[:], b1[:], f8[:], f8[:], b1[:])",
    "decide.decide_tick": "i8(f8, i8[:], f8[:], i8[:], f8[:], f8[:], f8[:], b1[:], f8[:], f8[:], f8[:], f8[:], b1[:], b1[:], b1[:], f8[:], b1[:], b1[:], b1[:, :], f8[:, :], i8[:], i8[:], f8[:, :], f8[:, :], b1[:, :], f8[:, :, :], i8[:], i8[:, :], b1[:, :], f8[:], b1[:, :], f8[:], i8[:], b1[:, :], f8[:, :], i8[:, :], i8[:, :], i8[:], f8[:])",
    "guards.choose": "b1(f8, i8[:], f8[:], f8[:], b1[:], f8[:], b1[:], f8[:], i8[:], b1[:, :], f8[:, :], i8[:, :], i8[:, :], i8, b1[:, :], f8[:, :], i8[:])",
    "numba_twins._avoid": "void(f8[:], f8[:], f8[:], f8[:], f8[:])",
    "numba_twins._base_frames": "void(f8[:, :], f8[:], f8[:, :], f8[:, :])",
    "numba_twins._bin_cells": "i8(f8[:, :], f8, f8[:], i8[:], i8[:], i8[:], i8[:], f8[:, :])",
    "numba_twins._blend": "void(f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], b1[:], b1[:], b1[:], f8[:], f8[:], b1[:])",
    "numba_twins._blend_weights": "void(f8[:], f8[:], b1[:], b1[:], b1[:], b1[:], f8[:], f8[:], f8[:])",
    "numba_twins._clearance_lower_bound": "void(f8[:, :], f8[:, :], f8[:])",
    "numba_twins.clearances_one": "i8(f8[:, :], f8[:, :], f8[:], f8[:], f8[:, :], f8[:, :], i8[:], f8[:], f8[:], f8[:], b1[:])",
    "numba_twins._close_contacts": "Tuple((f8, i8))(f8, i8, i8[:], i8[:], f8[:, :], i8[:], i8[:])",
    "numba_twins._contour_fit": "void(f8[:, :], b1[:, :], i8[:], i8, f8[:, :, :], f8[:, :, :], f8[:, :], f8, f8, i8, i8[:], f8[:, :], b1[:])",
    "numba_twins._contour_orient": "void(f8[:], i8[:], i8, i8[:], f8[:, :], f8[:], b1[:], f8[:])",
    "numba_twins._contour_points": "void(f8[:], f8[:, :], i8[:], f8[:, :, :], f8[:, :, :])",
    "numba_twins._contour_rows": "i8(b1[:, :], i8[:], b1[:])",
    "numba_twins._contour_trace": "i8(f8[:], f8[:, :], b1[:, :], f8, f8, i8, i8[:, :], b1[:, :], f8[:, :])",
    "numba_twins._contour_turn": "void(f8[:, :], f8[:, :], f8[:, :])",
    "numba_twins._count_mode_time": "void(f8[:, :], i8[:], f8)",
    "numba_twins._finite_base_frames": "b1(f8[:, :], f8[:], f8[:, :], f8[:, :])",
    "numba_twins._follower_error": "void(b1[:], f8[:], f8[:], f8[:], f8[:], f8[:])",
    "numba_twins._follower_sight_lines": "void(f8[:, :], i8[:], i8[:], f8[:], f8[:], f8[:], b1, f8[:, :], f8[:, :])",
    "numba_twins._integrate_unicycle": "void(f8[:, :], f8[:], f8[:], f8, f8[:, :])",
    "numba_twins._libm_probe_into": "void(f8[:], f8[:], f8[:, :])",
    "numba_twins._merge_clearances": "b1(f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], b1[:])",
    "numba_twins._mix": "void(f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:])",
    "numba_twins._neighbour_clean": "void(b1[:], b1[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], b1[:], f8[:], f8[:], f8[:], b1[:], b1[:])",
    "numba_twins._neighbour_noisy": "void(b1[:], b1[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:, :], f8[:, :], f8[:], f8[:], f8[:], b1[:], f8[:], f8[:], f8[:], b1[:], b1[:])",
    "numba_twins._neighbour_sample_rows": "void(f8[:], f8[:, :], i8[:], f8[:, :], b1[:], f8[:, :], i8[:], i8[:], i8[:], f8[:], f8[:], f8[:], b1[:], f8[:, :], b1[:, :])",
    "numba_twins._neighbour_visible": "void(b1[:], f8[:], f8[:], f8[:], f8[:], b1[:])",
    "numba_twins._neighbour_visible_los": "void(b1[:], f8[:], f8[:], f8[:], f8[:], i8[:], i8[:], i8[:], i8[:], b1[:])",
    "numba_twins._obstacle_bounds": "b1(f8[:, :], f8[:, :], f8[:], f8[:], f8[:])",
    "numba_twins._obstacle_clean": "void(i8[:], f8[:], b1[:], f8[:, :], f8[:, :], f8[:, :], b1[:, :], f8[:, :], f8[:, :], f8[:])",
    "numba_twins._obstacle_clip": "void(f8[:, :], b1[:, :], f8[:, :], f8[:, :], f8[:, :], f8[:])",
    "numba_twins._obstacle_hits": "void(i8[:], f8[:], b1[:], f8[:, :], f8[:, :], b1[:, :], f8[:, :])",
    "numba_twins._obstacle_rays": "void(f8[:, :], f8[:], f8[:], f8[:, :], f8[:], f8[:], b1, f8[:, :], f8[:, :])",
    "numba_twins._obstacle_sample": "i8(i8[:], f8[:], b1[:], f8[:, :], f8[:, :], f8[:, :], f8[:], f8, f8, i8, b1[:, :], f8[:, :], f8[:, :], i8[:, :], b1[:, :])",
    "numba_twins._outside_bounds": "void(f8[:, :], f8, f8, f8, f8, b1[:])",
    "numba_twins._pair_contacts": "b1(f8[:, :], i8[:], i8[:], f8[:], f8[:], f8[:], b1[:])",
    "numba_twins._pair_distances": "void(f8[:, :], i8[:], i8[:], f8[:])",
    "numba_twins._parallel": "void(f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:])",
    "numba_twins._parked_flags": "b1(f8[:], f8[:], i8[:], f8[:], f8, b1[:], b1[:], f8, b1[:], b1[:], b1[:], f8[:], b1[:])",
    "numba_twins._polygon_distance": "void(f8[:, :], f8[:, :], f8[:, :], i8[:], f8[:])",
    "numba_twins._relative_bearing": "void(f8[:], f8[:, :], i8[:], f8[:])",
    "numba_twins._relative_first": "void(f8[:, :], i8[:], f8[:], f8[:], f8[:], f8[:])",
    "numba_twins._relative_rows": "void(f8[:, :], i8[:], f8[:, :])",
    "numba_twins._sample_first": "i8(i8[:], f8[:], b1[:], f8[:, :], f8[:, :], f8[:, :], f8[:], f8, f8, i8, b1[:, :], f8[:, :], f8[:, :], i8[:, :], b1[:, :], f8[:, :], i8[:], f8[:, :])",
    "numba_twins._saturate": "void(f8[:], f8[:], f8[:], f8[:], f8, f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:])",
    "numba_twins._saturate_rows": "void(f8[:], f8[:], f8[:], f8[:], f8, f8[:, :], f8[:], f8[:])",
    "numba_twins._serial": "void(f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8[:], f8, f8, f8[:], f8[:], b1[:])",
    "numba_twins._sight_lines": "void(f8[:, :], f8[:, :], f8[:], f8[:], f8[:], b1, f8[:, :], f8[:, :])",
    "numba_twins.request_rays": "void(f8[:, :], f8[:], f8[:], f8[:, :], f8[:], f8[:], b1, i8[:], i8[:], f8[:], f8[:], f8[:], b1, f8[:, :], f8[:, :], f8[:, :], f8[:, :])",
    "numba_twins.step_frames": "b1(f8[:, :], f8[:], f8[:], f8, f8[:], f8[:, :], f8[:, :], f8[:, :])",
    "numba_twins._wrap_array": "void(f8[:], f8[:])",
    "numba_twins.quiet_check": "i8(f8[:, :], i8[:], i8[:], f8[:], f8[:, :], f8[:], f8[:], b1[:], b1[:], b1[:], f8[:, :], f8[:, :], i8[:], f8[:], f8[:])",
}


class BuildError(FctlError):
    """The twins cannot be built ahead of time here (no numba, no C compiler, a failed build)."""


def cache_dir() -> Path:
    """The folder the extension is cached in."""
    base = os.environ.get("FCTL_CACHE_DIR")
    if base:
        return Path(base) / "twins"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "fctl" / "twins"


def _version(package: str) -> str:
    """The package's version file, hashed (numba's and llvmlite's versioneer ``_version.py``):
    importlib.metadata takes ~4 ms a package, this ~0.1 ms, and a reinstall of another version
    changes it as surely."""
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        return "absent"
    stamp = Path(spec.origin).parent / "_version.py"
    return hashlib.sha256(stamp.read_bytes()).hexdigest() if stamp.is_file() else spec.origin


_KEY: str | None = None


def key() -> str:
    """The hash that names this source's build for this machine and these versions."""
    global _KEY
    if _KEY is None:
        digest = hashlib.sha256()
        for name in SOURCES:
            digest.update(name.encode() + b"\0" + (ROOT / name).read_bytes() + b"\0")
        for package in BUILT_WITH:
            digest.update(f"{package}={_version(package)}\0".encode())
        digest.update(f"numpy={np.__version__}\0".encode())
        digest.update(f"{sys.implementation.cache_tag}\0{platform.machine()}\0{SUFFIX}".encode())
        _KEY = digest.hexdigest()[:20]
    return _KEY


def module_name() -> str:
    return f"fctl_twins_{key()}"


def path() -> Path:
    """Where this source's build is (or would be)."""
    return cache_dir() / f"{module_name()}{SUFFIX}"


def built() -> bool:
    return path().is_file()


def load() -> ModuleType | None:
    """The built extension, imported; None where there is none for this source (or it cannot
    be imported: then the jit serves, as without a build)."""
    where = path()
    if not where.is_file():
        return None
    name = module_name()
    if name in sys.modules:
        return sys.modules[name]
    try:
        loader = importlib.machinery.ExtensionFileLoader(name, str(where))
        spec = importlib.util.spec_from_file_location(name, where, loader=loader)
        assert spec is not None
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
    except (ImportError, OSError):
        return None
    missing = [e for e in SIGNATURES if not hasattr(module, export_name(*e.rsplit(".", 1)))]
    if missing:  # not this source's build after all
        return None
    sys.modules[name] = module
    return module


def build(force: bool = False) -> Path:
    """Build the extension for this source and machine (`fctl twins build` prints how long it
    took: 15-30 s on the project's 2-core machines), unless it is there; its path. Raises
    BuildError where it cannot be built."""
    target = path()
    if target.is_file() and not force:
        return target
    try:
        import numba
    except ImportError as e:
        raise BuildError(f"numba cannot be imported ({e}), and it is what builds the twins (pip install 'fctl[fast]')") from None
    try:
        from numba.pycc import CC  # deprecated by numba, still shipped in 0.68
    except ImportError as e:  # gone from a later numba, or setuptools missing (its C build uses it)
        raise BuildError(f"numba {numba.__version__}'s ahead-of-time compiler cannot be imported ({e}); the twins stay jitted") from None
    from fctl.fast import compiler

    if compiler.AHEAD is not None:
        raise BuildError("the twins were loaded from a build in this process; build in a fresh one")
    import importlib

    modules = {m: importlib.import_module(f"fctl.fast.{m}") for m in {e.split(".")[0] for e in SIGNATURES}}
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        return _compile(CC, modules, target)
    except OSError as e:
        raise BuildError(f"cannot write the build to {target.parent} ({e.strerror or e}); set FCTL_CACHE_DIR to a writable folder") from None


def _compile(CC: Any, modules: dict[str, ModuleType], target: Path) -> Path:
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as tmp:
        cc = CC(module_name())
        cc.output_dir = tmp
        cc.verbose = False
        for entry, signature in SIGNATURES.items():
            module, name = entry.rsplit(".", 1)
            kernel = getattr(modules[module], name)
            cc.export(export_name(module, name), signature)(kernel.py_func)
        try:
            cc.compile()
        except Exception as e:  # distutils' and LLVM's errors: no common base class
            raise BuildError(f"numba's ahead-of-time compiler failed ({type(e).__name__}: {e}); it needs a C compiler") from None
        made = [p for p in Path(tmp).iterdir() if p.name.startswith(module_name()) and p.suffix in (".so", ".pyd")]
        if len(made) != 1:
            raise BuildError(f"numba's ahead-of-time compiler wrote {len(made)} extension files, expected 1")
        partial = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        try:
            shutil.copyfile(made[0], partial)
            os.replace(partial, target)  # whole or not at all, also for a process importing it now
        finally:
            partial.unlink(missing_ok=True)
    return target
