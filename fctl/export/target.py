"""Where ``fctl export`` writes, and how: the checks on ``-o`` and the all-or-nothing write.

An export never costs the user a file: the run's own files (its data, figures, page, batch
records) are never replaced, not even with ``--force``; any other existing file is replaced only
with ``--force``; ``-o`` naming a folder (``-o .``, ``-o /``) is refused, since ``-o`` names the
file to write. The file is written under a temporary name in its own folder and renamed into
place when complete, so a failure (a damaged run, a full disk, Ctrl-C) leaves the destination
as it was and no temporary file behind.

Typical use::

    target = output_path(run.path, "mcap", out, force=False)
    with atomic_file(target) as tmp:
        write_mcap(run, tmp)
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

from fctl.errors import PathError
from fctl.results.outdir import make_folder
from fctl.results.record import DATA_FILES, DERIVED_FILES, EXPORT_NAMES, VIEW_FILES

# Files a run directory holds that no export may replace: what a run, fctl plot/view/render and
# a batch write there (fctl.batch.worker's run.json, worker.log, traceback.txt).
RUN_FILES = frozenset((*DATA_FILES, *DERIVED_FILES, *VIEW_FILES, "run.json", "worker.log", "traceback.txt"))
# What an earlier export in a run directory may be called (sensed.npz is run data, listed above).
EXPORT_SUFFIXES = (".mcap", ".parquet", ".npz")


def output_path(run_dir: Path, fmt: str, out: str | Path | None, force: bool = False) -> Path:
    """The file to write the export to: ``out``, or the format's default name in the run
    directory; raises ``PathError`` (naming the path) when it must not be written."""
    target = Path(run_dir) / EXPORT_NAMES[fmt] if out is None else Path(out)
    if target.is_dir():
        raise PathError(
            target,
            "-o names a folder; it names the file to write",
            hint=f"give a file name, e.g. -o {target / EXPORT_NAMES[fmt]}",
        )
    logged = _logged_trajectory(Path(run_dir))
    if logged is not None and _resolved(target) == logged:
        raise PathError(
            target,
            "is the trajectory this run logged to Parquet; fctl export never replaces it (not even with --force)",
            hint=f"it already holds the rows; for a copy with scene.json and summary.json in its metadata, -o {Path(run_dir) / 'run.parquet'}",
        )
    if _is_run_file(Path(run_dir), target):
        raise PathError(
            target,
            "is one of the run's own files; fctl export never replaces it (not even with --force)",
            hint=f"write the export under another name, e.g. -o {Path(run_dir) / EXPORT_NAMES[fmt]}",
        )
    present = target.exists() or target.is_symlink()
    if present and not force:
        raise PathError(target, "already exists", hint="pass --force to replace it")
    if present and not target.is_symlink() and not target.is_file():
        raise PathError(target, "is not a regular file; fctl export replaces only files")
    make_folder(target.parent, "-o's folder")
    return target


def _is_run_file(run_dir: Path, target: Path) -> bool:
    """Whether ``target`` is (or would take the place of) a file of the run in ``run_dir``.

    Within the run's folder tree only new files and earlier exports may be written: a name the
    run uses, and any existing file that is not an export, belong to the run. The folder is
    compared resolved (``-o ../run/trajectory.csv`` or a link to the folder is the same file),
    the target itself is not: replacing a link replaces the link, not the file it points to.
    """
    try:
        where = target.parent.resolve() / target.name
        inside = where.relative_to(run_dir.resolve())
    except (OSError, ValueError):
        return False
    if len(inside.parts) == 1 and inside.name in RUN_FILES:
        return True
    exists = where.exists() or where.is_symlink()
    return exists and (where.suffix not in EXPORT_SUFFIXES or where.name in RUN_FILES)


def _logged_trajectory(run_dir: Path) -> Path | None:
    """trajectory.parquet, resolved, where the run logged its rows to it (not an export of a
    CSV run, which the export may replace)."""
    from fctl.results.files import trajectory_file

    path = trajectory_file(run_dir)
    return _resolved(path) if path.suffix == ".parquet" else None


def _resolved(path: Path) -> Path | None:
    """``path`` with its folder resolved (the file itself is not: a link is its own file)."""
    try:
        return path.parent.resolve() / path.name
    except OSError:
        return None


@contextlib.contextmanager
def atomic_file(target: Path) -> Iterator[Path]:
    """A fresh temporary path beside ``target``, renamed to ``target`` when the block ends
    normally and removed whichever way it ends otherwise (an error, KeyboardInterrupt)."""
    tmp = _fresh_temp(target)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def _fresh_temp(target: Path) -> Path:
    """Create an empty, uniquely named file in ``target``'s folder (hidden, ``.part``): a
    second export to the same target never writes into this one's file. Made with the
    user's umask, as the renamed file then keeps its mode."""
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.part")
    try:
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as err:
        raise PathError(target.parent, f"cannot write a file here: {err.strerror or err}") from None
    return tmp
