"""The ``fctl`` program's first module: an interrupt during start-up ends like any other.

Importing fctl's CLI takes a noticeable time (argparse, the package's modules); with Python's
default handler a Ctrl-C in that window printed a ``KeyboardInterrupt`` traceback. This module
imports nothing of fctl before it has replaced that handler by one that only notes the signal;
``fctl.cli.main`` then installs its own handler and, when a signal was noted, stops at once with
"fctl: interrupted" and exit status 1. (An interrupt in the few milliseconds before Python runs
any of fctl's code is Python's own.)
"""

from __future__ import annotations

import signal
import sys
from typing import Any

_early: list[int] = []


def _note(signum: int, frame: Any) -> None:
    _early.append(signum)


def main() -> int:
    """The console entry point (``fctl = fctl.entry:main``) and ``python -m fctl``."""
    previous = {sig: signal.signal(sig, _note) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        from fctl.cli import main as cli_main
    except KeyboardInterrupt:  # a handler of an imported module may still raise
        sys.stderr.write("fctl: interrupted\n")
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    try:
        return cli_main(interrupted_early=bool(_early))
    finally:
        # The command has ended and written what it had; the process only exits from here. A
        # second Ctrl-C landing now (``fctl.cli.main`` has put back Python's handler) would
        # end it as killed by SIGINT instead of with the command's exit status.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
