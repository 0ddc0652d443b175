"""One error hierarchy for everything a user can get wrong.

Every error that reaches a user names where it came from: a source span in a mission file
(``path:line:col``) or a key path in a YAML file (``world.yaml: walls[2].thickness``). The CLI
prints ``str(error)`` and exits with status 2; nothing else is needed to make it actionable.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Span:
    """A location in a text file; line and column count from 1."""

    path: str
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"


class FctlError(Exception):
    """Base of every error fctl reports to a user (exit status 2 from the CLI)."""

    def __init__(self, message: str, *, hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self) -> str:
        text = f"error: {self.message}"
        if self.hint:
            text += f" ({self.hint})"
        return text


class SourceError(FctlError):
    """An error at a position in a mission file, shown with the line and a caret."""

    def __init__(
        self,
        message: str,
        span: Span,
        *,
        hint: str | None = None,
        source_line: str | None = None,
    ) -> None:
        super().__init__(message, hint=hint)
        self.span = span
        self.source_line = source_line

    def __str__(self) -> str:
        text = f"{self.span}: {super().__str__()}"
        if self.source_line is not None:
            caret = " " * (max(self.span.column, 1) - 1) + "^"
            text += f"\n    {self.source_line.rstrip()}\n    {caret}"
        return text


class ConfigError(FctlError):
    """An error in a YAML file (world or robot profile) or a configuration value, by key."""

    def __init__(self, message: str, *, path: str, key: str = "", hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.path = path
        self.key = key

    def __str__(self) -> str:
        where = f"{self.path}: {self.key}" if self.key else self.path
        return f"{where}: {super().__str__()}"


class PathError(FctlError):
    """A file or folder fctl cannot use as asked (an output folder that is a file, ...)."""

    def __init__(self, path: object, message: str, *, hint: str | None = None) -> None:
        super().__init__(message, hint=hint)
        self.path = str(path)

    def __str__(self) -> str:
        return f"{self.path}: {super().__str__()}"


class ParameterError(FctlError):
    """A bad value given through the Python API or ``--set``: names the parameter."""

    def __init__(self, name: str, message: str, *, hint: str | None = None) -> None:
        super().__init__(f"{name}: {message}", hint=hint)
        self.name = name


class ErrorGroup(FctlError):
    """Several errors found in one file, reported together."""

    def __init__(self, errors: Sequence[FctlError]) -> None:
        super().__init__(f"{len(errors)} errors")
        self.errors = list(errors)

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)


def did_you_mean(word: str, candidates: Iterable[str]) -> str | None:
    """The hint ``did you mean X?`` for the closest candidate, or None when nothing is close."""
    matches = difflib.get_close_matches(word, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean {matches[0]}?" if matches else None
