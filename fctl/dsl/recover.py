"""After syntax errors, check what is left: every error of a file in one pass.

A broken statement stops the parse of the whole file, but the statements around it are
usually fine, and a user who fixes the syntax should not meet a second round of errors that
were there all along (``serial k=1 k=2`` three lines below an ``untill``). So the statements
that fail to parse alone are blanked (their lines kept empty, so positions do not move), the
rest is parsed and checked, and the errors of those checks are reported beside the syntax
errors, sorted by position.

Only errors that a statement has on its own are kept: a missing statement can make others look
wrong (an edge to a mode whose declaration is the broken line, a robot beyond a team size that
was not read), so references between statements, team-size and structure checks are left for
the run after the syntax is fixed. Warnings wait for that run too.

Typical use (``fctl.dsl.compile.analyse``)::

    except (SourceError, ErrorGroup) as err:
        raise_errors(with_intact_errors(err, text, path))
"""

from __future__ import annotations

from fctl.dsl.diagnostics import Diagnostic
from fctl.errors import ErrorGroup, FctlError, SourceError

# Checks whose result depends on one statement alone (fctl/dsl/check.py lists the codes).
_STANDALONE = frozenset({"duplicate", "unit", "range", "syntax", "unknown-name", "sweep"})


def with_intact_errors(err: FctlError, text: str, path: str) -> list[FctlError]:
    """``err``'s syntax errors and the standalone errors of the statements that parse."""
    from fctl.dsl.check import check_mission
    from fctl.dsl.parse import intact_mission

    syntax = list(err.errors) if isinstance(err, ErrorGroup) else [err]
    if not syntax or not all(isinstance(e, SourceError) for e in syntax):
        return syntax
    intact = intact_mission(text, path)
    if intact is None:
        return syntax
    mission, transform_errors = intact
    found: list[FctlError] = list(transform_errors)
    if mission is not None:
        found += [d.to_error() for d in check_mission(mission) if _standalone(d)]
    taken = {(e.span.line, e.span.column) for e in syntax if isinstance(e, SourceError)}
    extra: list[FctlError] = [e for e in found if isinstance(e, SourceError) and _at(e) not in taken]
    return sorted(syntax + extra, key=lambda e: _at(e) if isinstance(e, SourceError) else (0, 0))


def _at(err: SourceError) -> tuple[int, int]:
    return (err.span.line, err.span.column)


def _standalone(d: Diagnostic) -> bool:
    # "no mode called X" is a reference to another statement, which may be the broken one.
    return (
        d.severity == "error"
        and d.code in _STANDALONE
        and d.span.path != ""
        and not d.message.startswith("no mode called")
    )
