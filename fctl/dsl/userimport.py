"""Running the import of a mission's user code: its time limit, its exits, what it imported.

``run_import(what, call)`` runs ``call`` (a file's ``exec_module``, an ``import_module``, an
entry point) and turns every way it can end besides returning into ``ImportFailed``: an
exception, ``sys.exit``, a ``KeyboardInterrupt`` it raised itself, and a hang past the time
limit (``FCTL_USE_TIMEOUT`` seconds, default ``DEFAULT_TIMEOUT``; 0: no limit). A real Ctrl-C
during the import still interrupts the command. It returns the user's files that the import
brought in besides its own (``laws/gains.py`` imported by ``laws/konst.py``), each with the
sha256 it had then: what a batch must find unchanged to reuse a run.

Typical use::

    deps = run_import("konst.py", lambda: spec.loader.exec_module(module), root=module.__name__)

Limits: the time limit is a ``SIGALRM`` timer, so it applies in the main thread of a POSIX
process only (elsewhere the import runs unlimited), and it cannot stop C code that never returns
to the interpreter, nor code that catches ``BaseException`` and carries on.
"""

from __future__ import annotations

import builtins
import importlib.util
import os
import signal
import sys
import sysconfig
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType, ModuleType
from typing import Any

from fctl.errors import FctlError
from fctl.provenance import file_sha256

TIMEOUT_ENV = "FCTL_USE_TIMEOUT"
# Long enough for a user's file that imports scipy or torch on a cold disk, short enough that a
# `while True: pass` does not pass for a slow check.
DEFAULT_TIMEOUT = 10.0

# fctl's own source folder: its frames are the loader's, its modules are not user code.
FCTL_DIR = Path(__file__).resolve().parents[1]

# Process-wide, like sys.modules whose imports it follows: module name -> the modules it
# imported while user code was being loaded. A module that a second file finds already imported
# is followed through the edges recorded when it was first imported.
_EDGES: dict[str, set[str]] = {}


class ImportFailed(Exception):
    """The import did not return: ``message`` for the ``use`` line, ``detail`` the traceback."""

    def __init__(self, message: str, detail: str = "", hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.detail = detail
        self.hint = hint


class _TimedOut(BaseException):
    """Raised into the user's code by the timer; a BaseException, so ``except Exception``
    in that code does not swallow it."""


def time_limit() -> float:
    """The limit in seconds on one ``use``'s import (``FCTL_USE_TIMEOUT``); 0 means none."""
    text = os.environ.get(TIMEOUT_ENV, "").strip()
    if not text:
        return DEFAULT_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0 <= value < 1e6:  # also refuses nan and inf
        raise FctlError(
            f"{TIMEOUT_ENV}={text}: expected a number of seconds, 0 to 999999 (0: no limit)"
        )
    return value


def run_import(
    what: str,
    call: Callable[[], object],
    *,
    root: str,
    package: str | None = None,
    verb: str = "load",
    own: bool = False,
) -> tuple[tuple[Path, str], ...]:
    """Run ``call``, the import of the user code ``what`` (module ``root``); raises ImportFailed.

    Returns the user files it imported, with their sha256: ``root``'s own file too when
    ``own``. ``package``:
    the top-level package of a ``use pkg.mod``, whose modules count as the user's wherever they
    are installed. An ImportFailed that ``call`` raises itself passes unchanged.
    """
    limit = time_limit()
    before = set(sys.modules)
    with _interrupts() as interrupted, _recording():
        try:
            with _alarm(limit):
                call()
        except ImportFailed:
            raise
        except _TimedOut:
            raise ImportFailed(
                f"{what} did not finish importing within {limit:g} s",
                hint=f"a file that loops or waits at import; raise the limit with {TIMEOUT_ENV}=SECONDS (0: none)",
            ) from None
        except SystemExit as err:
            raise ImportFailed(
                f"{what} called sys.exit({err.code!r}) while being imported",
                detail=user_traceback(err),
                hint="a file a mission uses must define laws and events, not end the program",
            ) from None
        except KeyboardInterrupt as err:
            if interrupted:
                raise  # a real Ctrl-C: the command stops as interrupted
            raise ImportFailed(
                f"{what} raised KeyboardInterrupt while being imported", detail=user_traceback(err)
            ) from None
        except FctlError as err:
            raise ImportFailed(
                f"cannot {verb} {what}: {err.message}" + (f" ({err.hint})" if err.hint else ""),
                detail=user_traceback(err),
            ) from None
        except BaseException as err:  # noqa: BLE001 - any way user code ends is reported, located
            raise ImportFailed(
                f"cannot {verb} {what}: {type(err).__name__}: {err}", detail=user_traceback(err)
            ) from None
    new = set(sys.modules) - before
    names = _closure(root, new)
    return _user_files(names if own else names - {root}, package)


@contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    """Raise _TimedOut in this thread after ``seconds``; an earlier timer is restored after."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if seconds <= 0 or not usable:
        yield
        return

    def expire(signum: int, frame: FrameType | None) -> None:
        raise _TimedOut

    start = time.monotonic()
    previous = signal.signal(signal.SIGALRM, expire)
    old_delay, old_interval = signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if old_delay > 0:
            left = max(old_delay - (time.monotonic() - start), 1e-3)
            signal.setitimer(signal.ITIMER_REAL, left, old_interval)


@contextmanager
def _interrupts() -> Iterator[list[int]]:
    """A list that gets an entry when SIGINT arrives; the signal then goes where it went before.

    Tells a user's ``raise KeyboardInterrupt`` (a mission error) from the user's Ctrl-C.
    """
    seen: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return
    previous = signal.getsignal(signal.SIGINT)

    def note(signum: int, frame: FrameType | None) -> None:
        seen.append(signum)
        if callable(previous):
            previous(signum, frame)
        elif previous != signal.SIG_IGN:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, note)
    try:
        yield seen
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def _recording() -> Iterator[None]:
    """Note every ``import`` statement run meanwhile as an edge importer -> imported module.

    ``sys.modules`` alone shows only what is imported for the first time; a module some earlier
    user file imported is found through these edges.
    """
    original = builtins.__import__

    def recorder(
        name: str,
        globals: Mapping[str, Any] | None = None,  # noqa: A002 - __import__'s own names
        locals: Mapping[str, Any] | None = None,  # noqa: A002
        fromlist: Sequence[str] | None = (),
        level: int = 0,
    ) -> ModuleType:
        module = original(name, globals, locals, fromlist or (), level)
        importer = (globals or {}).get("__name__")
        if isinstance(importer, str):
            _note(importer, name, globals or {}, fromlist or (), level)
        return module

    builtins.__import__ = recorder
    try:
        yield
    finally:
        builtins.__import__ = original


def _note(importer: str, name: str, where: Mapping[str, Any], fromlist: Sequence[str], level: int) -> None:
    try:
        if level:
            package = where.get("__package__") or importer.rpartition(".")[0]
            name = importlib.util.resolve_name("." * level + name, package)
    except (ImportError, ValueError):
        return
    parts = name.split(".")
    targets = {".".join(parts[: i + 1]) for i in range(len(parts))}
    targets.update(f"{name}.{item}" for item in fromlist if f"{name}.{item}" in sys.modules)
    _EDGES.setdefault(importer, set()).update(targets)


def _closure(root: str, new: set[str]) -> set[str]:
    """``root``, every module reachable from it by the recorded edges, and the ``new`` ones
    (imported by other means than a statement, ``importlib.import_module``)."""
    seen = {root, *new}
    todo = list(seen)
    while todo:
        for target in _EDGES.get(todo.pop(), ()):
            if target not in seen:
                seen.add(target)
                todo.append(target)
    return seen


def _installed_roots() -> tuple[Path, ...]:
    """Where the standard library and installed packages live: not the user's code."""
    keys = ("stdlib", "platstdlib", "purelib", "platlib")
    roots = {Path(p).resolve() for k in keys if (p := sysconfig.get_paths().get(k))}
    return tuple(sorted(roots))


def _user_files(names: set[str], package: str | None) -> tuple[tuple[Path, str], ...]:
    installed = _installed_roots()
    found: dict[Path, str] = {}
    for name in sorted(names):
        module = sys.modules.get(name)
        file = getattr(module, "__file__", None)
        if not isinstance(file, str):
            continue
        path = Path(file).resolve()
        own_package = package is not None and name.split(".")[0] == package
        if path.is_relative_to(FCTL_DIR) or (not own_package and any(path.is_relative_to(r) for r in installed)):
            continue
        found[path] = file_sha256(path)
    return tuple(sorted(found.items()))


def user_traceback(err: BaseException) -> str:
    """The traceback from the user's own frames on (fctl's and importlib's left out)."""
    frames = traceback.extract_tb(err.__traceback__)
    prefix = str(FCTL_DIR) + os.sep
    mine = [f for f in frames if not f.filename.startswith(prefix) and not f.filename.startswith("<frozen")]
    lines = ["Traceback (most recent call last):\n", *traceback.format_list(mine)]
    lines += traceback.format_exception_only(type(err), err)
    return "".join(lines)
