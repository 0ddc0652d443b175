"""Output folders: made (or refused) with a clear message, and held by one writer at a time.

``fctl run``, ``fctl batch`` and ``fctl test`` (and every batch worker, on its run's folder)
write through ``claim``: it creates the folder, refuses a path that is a file, below a
file or not writable, and takes an exclusive lock on the folder itself. A second writer into the
same folder is refused at once instead of mixing its files with the first one's (run 1's
trajectory beside run 2's summary). The run-directory writer (``fctl.results.record.RunWriter``) claims
its folder too, before it clears anything, so every simulation that writes a run directory
(``fctl.simulate(out_dir=)``, ``Simulation(out_dir=)``, the GUI, a batch) holds the same lock.

The lock is ``flock`` on the folder's own file descriptor: no lock file joins the run
directory's contents, and the kernel drops the lock when its holder dies, even by SIGKILL, so a
crash never leaves a folder locked. Within one process the lock is re-entrant (a batch worker
claims its run's folder, then ``run_mission`` claims it again, then its ``RunWriter``), but a
``sole`` claim (a ``RunWriter``'s) is refused while another sole claim holds the folder: two
simulations of one process never write the same folder.

Typical use::

    with claim(Path("runs/fig7")) as out:
        ...  # write into out
"""

from __future__ import annotations

import errno
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fctl.errors import PathError

try:
    import fcntl
except ImportError:  # Windows: no flock; folders are then not locked
    fcntl = None  # type: ignore[assignment]


class FolderBusy(PathError):
    """Another fctl process is writing into the folder."""


class _Held:
    """The folders this process holds, with a count each: claims nest within one process.

    Module-level on purpose: a lock belongs to the process, and a nested claim of the same folder
    must not try (and fail) to lock it a second time.
    """

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.count: dict[tuple[int, int], tuple[int, int]] = {}  # (dev, inode) -> (fd, claims)
        self.sole: set[tuple[int, int]] = set()  # folders a sole claim holds


_HELD = _Held()


def make_folder(path: Path, what: str = "--out") -> Path:
    """Create ``path`` (and its parents); a clear error when it cannot be a folder we write."""
    if path.exists() and not path.is_dir():
        raise PathError(path, f"{what} names an existing file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise PathError(path, f"{what} lies below a file, not a folder") from None
    except NotADirectoryError:
        raise PathError(path, f"{what} lies below a file, not a folder") from None
    except OSError as err:
        raise PathError(path, f"cannot create {what}: {err.strerror or err}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise PathError(path, f"{what} is not writable")
    return path


@contextmanager
def claim(path: Path, what: str = "--out", *, sole: bool = False) -> Iterator[Path]:
    """Create ``path`` and hold it as this process's output folder for the ``with`` block.

    Raises ``FolderBusy`` when another process holds it (or, ``sole``, another sole claim of
    this process) and ``FctlError`` when it cannot be created or written.
    """
    make_folder(path, what)
    if fcntl is None:
        yield path
        return
    key = _lock(path, what)
    try:
        if sole:
            with _sole(path, key):
                yield path
        else:
            yield path
    finally:
        _release(key)


def _busy(path: Path, who: str, hint: str = "wait for it to finish") -> FolderBusy:
    return FolderBusy(
        path, f"{who} is writing into this folder", hint=f"{hint}, or write into another folder"
    )


@contextmanager
def _sole(path: Path, key: tuple[int, int]) -> Iterator[None]:
    with _HELD.lock:
        if key in _HELD.sole:
            raise _busy(path, "another simulation of this process", "close() it first")
        _HELD.sole.add(key)
    try:
        yield
    finally:
        with _HELD.lock:
            _HELD.sole.discard(key)


def _lock(path: Path, what: str) -> tuple[int, int]:
    """Lock ``path`` (or count one more claim of a folder this process holds); its key."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError as err:
        raise PathError(path, f"cannot open {what}: {err.strerror or err}") from None
    st = os.fstat(fd)
    key = (st.st_dev, st.st_ino)
    with _HELD.lock:
        held = _HELD.count.get(key)
        if held is not None:
            _HELD.count[key] = (held[0], held[1] + 1)
            os.close(fd)
            fd = -1
    if fd >= 0:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise _busy(path, "another fctl process") from None
            raise PathError(path, f"cannot lock {what}: {err.strerror or err}") from None
        with _HELD.lock:
            _HELD.count[key] = (fd, 1)
    return key


def _release(key: tuple[int, int]) -> None:
    with _HELD.lock:
        fd, claims = _HELD.count[key]
        if claims > 1:
            _HELD.count[key] = (fd, claims - 1)
            return
        del _HELD.count[key]
    os.close(fd)  # closing the last descriptor drops the flock
