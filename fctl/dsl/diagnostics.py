"""Diagnostics: what a static check found, where, and how bad it is.

An error stops compilation; a warning does not (``fctl check`` prints both). Each diagnostic
has a short ``code`` naming the check that raised it, so tests and tools can tell them apart.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from fctl.dsl import ast
from fctl.errors import SourceError, Span, did_you_mean


@dataclass(frozen=True)
class Diagnostic:
    """One finding of a check, printed like a compiler message."""

    severity: str  # "error" or "warning"
    code: str
    message: str
    span: Span
    hint: str | None = None
    source_line: str | None = None

    def to_error(self) -> SourceError:
        return SourceError(self.message, self.span, hint=self.hint, source_line=self.source_line)

    def __str__(self) -> str:
        text = f"{self.span}: {self.severity}: {self.message}"
        if self.hint:
            text += f" ({self.hint})"
        if self.source_line is not None:
            caret = " " * (max(self.span.column, 1) - 1) + "^"
            text += f"\n    {self.source_line.rstrip()}\n    {caret}"
        return text


@dataclass
class Reporter:
    """Collects diagnostics for one mission, with the source line of each."""

    mission: ast.Mission
    found: list[Diagnostic] = field(default_factory=list)

    def error(
        self, code: str, message: str, where: ast.Node | Span, hint: str | None = None
    ) -> None:
        self._add("error", code, message, where, hint)

    def warning(
        self, code: str, message: str, where: ast.Node | Span, hint: str | None = None
    ) -> None:
        self._add("warning", code, message, where, hint)

    def _add(
        self, severity: str, code: str, message: str, where: ast.Node | Span, hint: str | None
    ) -> None:
        if isinstance(where, ast.Node):
            span = where.span
            if where.origin:
                message += f" (from {where.origin})"
        else:
            span = where
        line = self.mission.source_line(span.line) if span.path == self.mission.path else None
        diag = Diagnostic(severity, code, message, span, hint, line)
        if diag not in self.found:
            self.found.append(diag)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.found if d.severity == "error"]


def suggest(word: str, candidates: Iterable[str]) -> str | None:
    """``did you mean X?``: difflib's closest match, or a name one edit away (d1 -> d0).

    difflib's ratio misses one-letter slips in short names, the commonest kind in a mission.
    """
    names = sorted(set(candidates))
    hint = did_you_mean(word, names)
    if hint is None:
        close = [c for c in names if len(c) >= 2 and _one_edit(word, c)]
        hint = f"did you mean {close[0]}?" if close else None
    return hint


def _one_edit(a: str, b: str) -> bool:
    if a == b or abs(len(a) - len(b)) > 1:
        return False
    if len(a) == len(b):
        return sum(x != y for x, y in zip(a, b, strict=True)) == 1
    short, long = (a, b) if len(a) < len(b) else (b, a)
    return any(long[:i] + long[i + 1 :] == short for i in range(len(long)))
