"""Exit statuses and error lines: the command line's conventions, in one place.

Exit status: 0 success; 1 an expectation failed or the run failed; 2 a usage or mission error.
Library functions return outcomes and raise ``FctlError``; only ``fctl.cli`` maps them here.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable
from pathlib import Path

from fctl.errors import FctlError
from fctl.run import RunKind, RunOutcome

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2

EXIT_STATUS: dict[RunKind, int] = {
    "ok": EXIT_OK,
    "expectation_failed": EXIT_FAILED,
    "failed": EXIT_FAILED,
    "usage_error": EXIT_USAGE,
}


def exit_status(outcome: RunOutcome) -> int:
    """The exit status of a run's outcome."""
    return EXIT_STATUS[outcome.kind]


def err(message: str) -> None:
    """One message on stderr, ending in exactly one newline."""
    sys.stderr.write(message.rstrip("\n") + "\n")


def write_paths(make: Callable[[], Iterable[Path]], show: Callable[[list[Path]], None] | None = None) -> int:
    """Run a command that writes files: print each path written (or ``show`` them), 0; or
    the error on stderr, 2 (a bad run directory or option, or a file that cannot be written)."""
    try:
        paths = list(make())
    except FctlError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if show is not None:
        show(paths)
    else:
        for p in paths:
            print(p)
    return EXIT_OK
