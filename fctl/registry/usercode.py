"""Calling a user's registered code (a law, an event) during a run.

A user's law or event runs under two rules the built-in ones do not need (their arrays and
outputs stay exactly as before): whatever it raises, ``SystemExit`` included, becomes a
``UserCodeError`` naming it, its file and the time (``call_user``); and it reads read-only
views of the engine's arrays (``read_only``), so a write raises instead of changing the run.

Typical use::

    out = call_user(law, "the command", t, lambda: law.evaluate(read_only_inputs(x), p))
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from fctl.errors import FctlError


class UserCode(Protocol):
    """What a message needs of a registered law or event."""

    @property
    def name(self) -> str: ...

    @property
    def origin(self) -> str: ...


class UserCodeError(FctlError):
    """A user's law or event raised during the run; ``detail`` holds their traceback."""

    def __init__(self, message: str, detail: str = "") -> None:
        super().__init__(message)
        self.detail = detail

    def __str__(self) -> str:
        text = f"error: {self.message}"
        return f"{text}\n{self.detail.rstrip()}" if self.detail.strip() else text


def call_user(
    owner: UserCode, what: str, t: float | None, call: Callable[[], Any], kind: Literal["law", "event", "sensor"] = "law"
) -> Any:
    """Run a user's law, event or sensor (``kind``); whatever it raises becomes a UserCodeError that
    names it, its file and the time, with the user's own frames of the traceback.

    ``KeyboardInterrupt`` stays an interrupt (the run ends as interrupted, not failed).
    """
    try:
        return call()
    except (Exception, SystemExit) as err:  # a user's code may raise anything; report it as theirs
        what_err = f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
        at = f" at t = {t:g} s" if t is not None else ""
        raise UserCodeError(
            f"{what} of {kind} {owner.name!r} ({owner.origin}) raised{at}: {what_err}",
            user_traceback(err),
        ) from err


def user_traceback(err: BaseException) -> str:
    """The traceback from the user's own frames on (fctl's and numpy's left out)."""
    frames = [f for f in traceback.extract_tb(err.__traceback__) if not f.filename.startswith(_FCTL_DIR)]
    lines = ["Traceback (most recent call last):\n", *traceback.format_list(frames)] if frames else []
    return "".join([*lines, *traceback.format_exception_only(type(err), err)])


# fctl's own source folder: frames in it are the engine's, not the user's.
_FCTL_DIR = str(Path(__file__).resolve().parents[1]) + "/"


def read_only(a: np.ndarray) -> Any:
    """A read-only view of ``a``: O(1) whatever the team's size, and a write raises."""
    view = a.view()
    view.flags.writeable = False
    return view
