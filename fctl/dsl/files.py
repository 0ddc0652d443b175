"""What ``fctl check`` and ``fctl fmt`` do to one mission file: (exit status, text to print).

Status 0: fine (warnings may be printed); 1: ``fmt --check`` found a file to reformat; 2: the
file has errors or cannot be read. Neither raises for a user's mistake.
"""

from __future__ import annotations

import difflib
import math
import os
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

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
        compiled = build(a, text, path)
    except FctlError as err:
        return 2, "\n".join(lines + [str(err)])
    start = singular_start(compiled.scenario)
    lines += [f"{_team_span(compiled.mission, path)}: warning: {w}" for w in start]
    lines.append(f"{path}: note: {output_note(compiled.scenario)}")
    warnings = len(a.diagnostics) + len(start)
    lines.append(
        f"{path}: ok" + (f" ({warnings} warning{'s' if warnings != 1 else ''})" if warnings else "")
    )
    return 0, "\n".join(lines)


# Serial tracking, eq. (3), divides by cos(beta): a follower starting within this angle of
# |beta| = 90 deg (abreast of its target) starts on its singular set and saturates at once.
SINGULAR_MARGIN = math.radians(10.0)


def singular_start(scenario: Any) -> list[str]:
    """Warnings for followers whose first mode tracks serially from a singular start."""
    import numpy as np

    from fctl.geometry import relative_state

    automaton = scenario.automaton
    mode = next((m for m in automaton.modes if m.name == automaton.initial), None)
    if mode is None or mode.term("serial") is None:
        return []
    targets = np.array(scenario.team.targets, dtype=np.int64)
    d, beta, _ = relative_state(np.array(scenario.team.poses, dtype=float), targets)
    bad = np.flatnonzero((targets >= 0) & (np.abs(np.abs(beta) - math.pi / 2) < SINGULAR_MARGIN))
    if bad.size == 0:
        return []
    robots = ", ".join(str(i + 1) for i in bad[:10]) + (", ..." if bad.size > 10 else "")
    return [
        f"robots {robots} start abreast of their targets (|beta| near 90 deg), on the singular "
        f"set of serial tracking in mode '{mode.name}': their first commands saturate "
        "(start them in a column, 'team N column', or begin with a parallel mode)"
    ]


def output_note(scenario: Any) -> str:
    """The expected size of the run's trajectory file, and the limit beyond which it is refused."""
    from fctl.results.record import MAX_OUTPUT_BYTES, expected_file, human_bytes

    name, rows, size = expected_file(scenario)
    text = f"expected output: {name} about {human_bytes(size)} ({rows:,} rows)"
    if size > MAX_OUTPUT_BYTES:
        text += f", over the limit of {human_bytes(MAX_OUTPUT_BYTES)}: run with --allow-large-output"
    return text


def output_warning(scenario: Any, threshold: float) -> str | None:
    """What to do about a run whose expected trajectory.csv passes ``threshold`` bytes (log to
    Parquet, log less often), or None below it."""
    from fctl.results.record import expected_file, expected_output, human_bytes

    rows, size = expected_output(scenario)
    if size <= threshold:
        return None
    ways = []
    if scenario.trajectory != "parquet":
        parquet = expected_file(scenario, "parquet")[2]
        ways.append(f"log to Parquet (`trajectory parquet` or --trajectory parquet: about {human_bytes(parquet)})")
    lower = _fitting_log_rate(scenario, threshold)
    if lower is not None:
        rate, name, smaller = lower
        ways.append(f"log less often (`rates log={rate:g}Hz`: {name} about {human_bytes(smaller)})")
    advice = " or ".join(ways) if ways else "shorten the run or the team"
    return f"trajectory.csv would be about {human_bytes(size)} ({rows:,} rows), over {human_bytes(threshold)}: {advice}"


# The lowest log rate output_warning suggests: below it a run logs too little to plot.
MIN_SUGGESTED_LOG_RATE = 0.1


def _fitting_log_rate(scenario: Any, threshold: float) -> tuple[float, str, int] | None:
    """(rate, file, bytes) at the highest log rate below the mission's, a whole fraction of
    the control rate, whose trajectory file (in the run's format) stays within ``threshold``;
    None when none from ``MIN_SUGGESTED_LOG_RATE`` up does."""
    from fctl.results.record import estimate_rows, expected_file

    name, rows, size = expected_file(scenario)
    per_row = size / max(rows, 1)
    t = scenario.timing
    every = max(1, int(round(t.control_rate / t.log_rate))) + 1
    while t.control_rate / every >= MIN_SUGGESTED_LOG_RATE:
        rate = t.control_rate / every
        smaller = int(estimate_rows(scenario.team.size, scenario.duration, t.control_rate, rate) * per_row)
        if smaller <= threshold:
            return rate, name, smaller
        # Halving the rows each step keeps this a handful of estimates for any run.
        every = every + 1 if every < 20 else every * 2
    return None


def _team_span(mission: Any, path: Path) -> str:
    from fctl.dsl import ast

    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    return str(team.span) if team is not None else f"{path}:1:1"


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
