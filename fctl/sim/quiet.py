"""Importing PyBullet without its ``pybullet build time: ...`` line on the terminal.

PyBullet's C module prints that line to standard error when it is imported, below Python, so
``contextlib.redirect_stderr`` does not see it: file descriptor 2 is pointed at the null
device for the import instead (C's stdio flushed before it comes back). Modules that use
PyBullet import it as ``p = import_pybullet()``; whichever runs first does the quiet import,
the others get the module from ``sys.modules``.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from types import ModuleType


def _flush_c_stdio() -> None:
    try:
        # The process's own symbols (dlopen of NULL) hold the C library it runs on:
        # ctypes.util.find_library would search for it by running ldconfig in a subprocess
        # (~5 ms, and the import of subprocess) at each process's first import of PyBullet.
        ctypes.CDLL(None).fflush(None)
        return
    except (OSError, AttributeError, TypeError):
        pass
    try:
        from ctypes import util

        ctypes.CDLL(util.find_library("c")).fflush(None)
    except (OSError, AttributeError, TypeError):
        # No C library to reach (an unusual platform): the banner may show, nothing breaks.
        pass


def import_pybullet() -> ModuleType:
    """The ``pybullet`` module, imported without the banner it prints."""
    loaded = sys.modules.get("pybullet")
    if loaded is not None:
        return loaded
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        # No file descriptor 2 to redirect (an embedding host): import as is.
        return importlib.import_module("pybullet")
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        try:
            return importlib.import_module("pybullet")
        finally:
            _flush_c_stdio()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
