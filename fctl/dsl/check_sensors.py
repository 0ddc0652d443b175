"""Checks of a mission's ``sensor`` statements: the kind, the instance's name, its settings.

``sensor gps = position noise=0.05m rate=5Hz`` fits an instance of a registered sensor
(``fctl.registry.sensors``, a built-in or a user's loaded with ``use``). Its kind must be
registered, its settings are those the registration declares (``fctl.dsl.schema.sensor_specs``:
types, units and ranges from each ``SensorSetting``), and its name must tell it apart wherever
it is written after a robot (``robot 1: gps noise=0.1``): no two instances share a name, and
none takes the name of a law, of the engine's own sensors or of a ``robot N:`` keyword. Of the
engine's own two sensors, a second ray fan is an instance (``sensor front = obstacle``); the
neighbour sensor has none (its one measurement of each target is what the laws act on).

Typical use::

    rates = check_sensors(mission, reporter)     # {instance: (its rate in Hz, the node)}
"""

from __future__ import annotations

from fctl.dsl import ast
from fctl.dsl.check import check_params
from fctl.dsl.diagnostics import Reporter, suggest
from fctl.dsl.schema import sensor_specs
from fctl.dsl.structure import all_of, fits_instance
from fctl.registry.laws import law_names
from fctl.registry.sensors import RESERVED, all_sensors, pair_limit_problem

# Words after ``robot N:`` that never reach an instance: the engine's sensors and the other
# sections are read as sections, ``profile`` as the profile clause.
TAKEN = (*RESERVED, "limits", "rates", "switching", "profile")


def check_sensors(mission: ast.Mission, r: Reporter) -> dict[str, tuple[float, ast.Param]]:
    """Report every problem of the ``sensor`` statements; each instance's written rate (Hz)."""
    laws = set(law_names())
    first: dict[str, ast.SensorStmt] = {}
    rates: dict[str, tuple[float, ast.Param]] = {}
    for stmt in all_of(mission, ast.SensorStmt):
        name = stmt.name.text
        _check_name(stmt, r, laws, first.get(name))
        first.setdefault(name, stmt)
        if not _known_kind(stmt, r):
            continue
        values = check_params(r, stmt.params, sensor_specs(stmt.kind.text), f"sensor {name}")
        rate = values.get("rate")
        if isinstance(rate, float) and rate > 0.0:
            rates.setdefault(name, (rate, next(p for p in stmt.params if p.name == "rate")))
    return rates


def check_pair_sensors(mission: ast.Mission, r: Reporter, n: int | None) -> None:
    """Refuse, at its statement, a per-pair sensor in a team too large for its N x N reading."""
    if n is None:
        return
    kinds = all_sensors()
    for stmt in all_of(mission, ast.SensorStmt):
        kind = kinds.get(stmt.kind.text)
        problem = None if kind is None else pair_limit_problem(kind, n)
        if problem is not None:
            r.error("range", problem, stmt, hint="measure neighbours with the neighbour sensor (its pairs in range only), or use a smaller team")


def _check_name(stmt: ast.SensorStmt, r: Reporter, laws: set[str], earlier: ast.SensorStmt | None) -> None:
    name = stmt.name.text
    named = "name the instance: 'sensor NAME = KIND ...'"
    if name in TAKEN:
        r.error(
            "unknown-name",
            f"a sensor instance cannot be named {name!r}: 'robot N: {name} ...' means the {name} clause",
            stmt.name,
            hint=named,
        )
    elif name in laws:
        r.error(
            "duplicate",
            f"a sensor instance cannot be named {name!r}, the name of a law: 'robot N: {name} ...' would mean either",
            stmt.name,
            hint=named,
        )
    elif earlier is not None:
        r.error(
            "duplicate",
            f"sensor {name} is fitted twice",
            stmt.name,
            hint=f"first at line {earlier.span.line}; two instances of one kind need two names: 'sensor front = {stmt.kind.text} ...'",
        )


def _known_kind(stmt: ast.SensorStmt, r: Reporter) -> bool:
    kind = stmt.kind.text
    if fits_instance(stmt):
        return True
    if kind in RESERVED:
        r.error(
            "unknown-name",
            f"the {kind} sensor is the engine's own: it is set in its own statement, not with 'sensor'",
            stmt.kind,
            hint=f"write '{kind} range=...'",
        )
        return False
    known = sorted(k for k, s in all_sensors().items() if s.fittable)
    hint = suggest(kind, known) or "registered sensors: " + ", ".join(known) + " (or a user's, loaded with 'use')"
    r.error("unknown-name", f"unknown sensor {kind!r}", stmt.kind, hint=hint)
    return False

