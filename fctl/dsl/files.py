"""What ``fctl check`` and ``fctl fmt`` do to one mission file: (exit status, text to print).

Status 0: fine (warnings may be printed); 1: ``fmt --check`` found a file to reformat; 2: the
file has errors or cannot be read. Neither raises for a user's mistake.
"""

from __future__ import annotations

import difflib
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
    """``fctl fmt``: rewrite in canonical form (keeping comments); with ``check`` only report,
    with the unified diff of what would change."""
    path = Path(path)
    try:
        text = read_mission(path)
        new = format_source(parse_mission(text, str(path)))
    except FctlError as err:
        return 2, str(err)
    if new == text:
        return 0, ""
    if check:
        diff = difflib.unified_diff(
            text.splitlines(keepends=True),
            new.splitlines(keepends=True),
            fromfile=str(path),
            tofile=f"{path} (formatted)",
        )
        return 1, "".join(diff) + f"{path}: would be reformatted"
    tmp = path.with_name(path.name + ".part")
    try:
        tmp.write_text(new, encoding="utf-8")
        tmp.replace(path)
    except OSError as err:
        return 2, f"{path}: error: cannot write: {err.strerror or err}"
    return 0, f"{path}: reformatted"
