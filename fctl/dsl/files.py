"""What ``fctl check`` and ``fctl fmt`` do to one mission file: (exit status, text to print).

Status 0: fine (warnings may be printed); 1: ``fmt --check`` found a file to reformat; 2: the
file has errors or cannot be read. Neither raises for a user's mistake.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from pathlib import Path

from fctl.dsl.compile import analyse, build
from fctl.dsl.format import format_source
from fctl.dsl.parse import parse_mission, read_mission
from fctl.errors import FctlError


def check_file(path: Path, overrides: Mapping[str, str] | None = None) -> tuple[int, str]:
    """``fctl check``: (exit status, text to print): 0 with warnings, 2 with errors."""
    path = Path(path)
    try:
        text = read_mission(path)
        a = analyse(text, str(path), overrides, base_dir=path.parent)
    except FctlError as err:
        return 2, str(err)
    lines = [str(d) for d in a.diagnostics]
    if a.errors:
        return 2, "\n".join(lines)
    try:
        build(a, text, path)
    except FctlError as err:
        return 2, "\n".join(lines + [str(err)])
    warnings = len(a.diagnostics)
    lines.append(
        f"{path}: ok" + (f" ({warnings} warning{'s' if warnings != 1 else ''})" if warnings else "")
    )
    return 0, "\n".join(lines)


def format_file(path: Path, check: bool = False) -> tuple[int, str]:
    """``fctl fmt``: rewrite in canonical form (keeping comments); with ``check`` only report."""
    path = Path(path)
    try:
        text = read_mission(path)
        new = format_source(parse_mission(text, str(path)))
    except FctlError as err:
        return 2, str(err)
    if new == text:
        return 0, ""
    if check:
        return 1, f"{path}: would be reformatted"
    try:
        _rewrite(path, new)
    except OSError as err:
        return 2, f"{path}: error: cannot write: {err.strerror or err}"
    return 0, f"{path}: reformatted"


def _rewrite(path: Path, text: str) -> None:
    """Replace the file's content atomically, as an editor would: through a symlink to the file
    it names (the link stays a link) and with the file's permission bits kept."""
    target = path.resolve()
    mode = stat.S_IMODE(os.stat(target).st_mode)
    tmp = target.with_name(target.name + ".part")
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
