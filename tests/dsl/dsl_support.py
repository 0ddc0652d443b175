"""Helpers for the mission-language tests: parse or check a text, look at diagnostics.

Imported by name (``from dsl_support import ...``), like the other test folders' helpers.
"""

from __future__ import annotations

from pathlib import Path

from fctl.dsl import check_mission, parse_mission
from fctl.dsl.diagnostics import Diagnostic

MISSIONS = Path(__file__).resolve().parents[1] / "data" / "missions"
GOLDEN = Path(__file__).resolve().parents[1] / "golden"


def diagnostics(text: str, **kwargs: object) -> list[Diagnostic]:
    """The diagnostics of a mission given as text (world and robot only when passed)."""
    return check_mission(parse_mission(text, "t.mission"), **kwargs)  # type: ignore[arg-type]


def codes(text: str, severity: str | None = None, **kwargs: object) -> list[str]:
    return [
        d.code for d in diagnostics(text, **kwargs) if severity is None or d.severity == severity
    ]
