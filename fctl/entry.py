"""The ``fctl`` program's first module: an interrupt during start-up ends like any other.

Importing fctl's CLI takes a noticeable time (argparse, the package's modules); with Python's
default handler a Ctrl-C in that window printed a ``KeyboardInterrupt`` traceback. So the first
statement this module runs replaces that handler by one that only notes the signal, before any
import that takes time (``_signal`` is built into the interpreter and already loaded). The
console script and ``python -m fctl`` reach this module through ``fctl/__init__.py``, which
imports nothing at run time, so fctl's code never runs under Python's handler. ``fctl.cli.main``
then installs its own handler and, when a signal was noted, stops at once with
"fctl: interrupted" and exit status 1. (An interrupt before Python runs any of fctl's code,
while the interpreter starts and ``site`` processes the ``.pth`` files, is Python's own.)

Importing this module is starting the program: nothing but the entry points imports it.
"""

from __future__ import annotations

import _signal  # type: ignore[import-not-found]  # no stub; ``signal`` would import enum first
import sys

_early: list[int] = []
try:
    _BEFORE = {
        sig: _signal.signal(sig, lambda signum, frame: _early.append(signum))
        for sig in (_signal.SIGINT, _signal.SIGTERM)
    }
except ValueError:  # imported outside the main thread: no handler can be set there
    _BEFORE = {}


def main() -> int:
    """The console entry point (``fctl = fctl.entry:main``) and ``python -m fctl``."""
    try:
        from fctl.cli import main as cli_main
    except KeyboardInterrupt:  # a handler of an imported module may still raise
        sys.stderr.write("fctl: interrupted\n")
        return 1
    try:
        # The list itself, read once the CLI's handler has replaced ours: a signal noted in
        # between is not lost.
        return cli_main(interrupted_early=_early)
    finally:
        # The command has ended and written what it had; the process only exits from here. A
        # second Ctrl-C landing now (``fctl.cli.main`` has put back the handler it found) would
        # end it as killed by SIGINT instead of with the command's exit status.
        for sig in _BEFORE:
            _signal.signal(sig, _signal.SIG_IGN)
