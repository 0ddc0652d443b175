"""The ``fctl`` command line: parse arguments, call the public API, return an exit status.

Exit status: 0 success; 1 an expectation failed or the run failed; 2 a usage or mission error
(``fctl.cli.status``). Errors a user can fix are printed as ``path:line:col: error: ...`` (or
``file: key: error``), never as a Python traceback. This package is the only part of fctl that
prints or picks an exit status: one module per command or group of commands.
"""

from __future__ import annotations

import argparse
import signal
import threading
from collections.abc import Callable, Collection, Sequence
from typing import Any

from fctl.cli.parser import build_parser
from fctl.cli.status import EXIT_FAILED, EXIT_USAGE, err
from fctl.errors import FctlError


class _Interrupts:
    """SIGINT and SIGTERM stop the command once: the first raises ``KeyboardInterrupt``, later
    ones are ignored while the command writes what it has (a second Ctrl-C landing in the
    summary's write would lose it). SIGKILL still stops everything at once."""

    def __init__(self) -> None:
        self.seen = False
        self.previous: dict[int, Any] = {}

    def __call__(self, signum: int, frame: Any) -> None:
        if self.seen:
            return
        self.seen = True
        raise KeyboardInterrupt

    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return  # signal handlers can only be set from the main thread
        for sig in (signal.SIGINT, signal.SIGTERM):
            self.previous[sig] = signal.signal(sig, self)

    def restore(self) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)


def _command(name: str) -> Callable[[argparse.Namespace], int]:
    # Each command's module is imported when it runs: `fctl check` pays nothing for plots.
    import importlib

    module, function = COMMANDS[name]
    return getattr(importlib.import_module(f"fctl.cli.{module}"), function)  # type: ignore[no-any-return]


COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("run", "cmd_run"),
    "check": ("check", "cmd_check"),
    "graph": ("graph", "cmd_graph"),
    "theory": ("theory", "cmd_theory"),
    "plot": ("figures", "cmd_plot"),
    "render": ("figures", "cmd_render"),
    "view": ("figures", "cmd_view"),
    "export": ("figures", "cmd_export"),
    "fmt": ("check", "cmd_fmt"),
    "test": ("test", "cmd_test"),
    "batch": ("batch", "cmd_batch"),
    "twins": ("twins", "cmd_twins"),
}


# Commands that build simulations (and so read FCTL_KERNEL, fctl.fast).
SIMULATING = ("run", "batch", "test")


def main(argv: Sequence[str] | None = None, *, interrupted_early: bool | Collection[int] = False) -> int:
    """Run the command in ``argv``; ``interrupted_early`` true (or a non-empty collection, read
    once this function's handler is in place): a signal came during start-up (``fctl.entry``),
    so stop as interrupted before doing anything."""
    interrupts = _Interrupts()
    try:
        # First of all: an interrupt during start-up must end like any other, not in a traceback.
        interrupts.install()
        if interrupted_early:
            raise KeyboardInterrupt
        args = build_parser().parse_args(argv)
        if args.command in SIMULATING:
            from fctl import fast

            fast.check_environment()  # a bad FCTL_KERNEL is an error before anything is written
        if getattr(args, "no_user_code", False):  # fctl.dsl is imported only when it is asked for
            from fctl.dsl.uses import refuse_user_code

            with refuse_user_code("--no-user-code refuses user code"):
                return _command(args.command)(args)
        return _command(args.command)(args)
    except FctlError as error:
        err(str(error))
        return EXIT_USAGE
    except KeyboardInterrupt:
        err("fctl: interrupted")
        return EXIT_FAILED
    except BrokenPipeError:
        return EXIT_FAILED
    finally:
        interrupts.restore()
