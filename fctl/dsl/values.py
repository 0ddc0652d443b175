"""Turning a written value into the SI value its parameter takes, or saying why it cannot be.

``convert(value, spec)`` is used twice: by ``fctl.dsl.check``, which reports each
``ValueProblem`` as a located diagnostic, and by ``fctl.dsl.compile``, which only runs on a
mission that checked clean and so never sees one.
"""

from __future__ import annotations

import math

from fctl.automaton.model import Ramp
from fctl.dsl import ast
from fctl.dsl.diagnostics import suggest
from fctl.dsl.format import format_value
from fctl.dsl.schema import BOOL_WORDS, RULES, Spec
from fctl.dsl.units import MAX_MAGNITUDE, SI_NAMES, UnitError, to_si
from fctl.scenario import timefn

Converted = float | int | bool | str | tuple[float, ...] | Ramp | timefn.Expr


class ValueProblem(ValueError):
    """Why a value does not fit its parameter; ``node`` is the part to point at."""

    def __init__(
        self, message: str, node: ast.Node, hint: str | None = None, code: str = "range"
    ) -> None:
        super().__init__(message)
        self.message = message
        self.node = node
        self.hint = hint
        self.code = code  # "unit" or "range", the diagnostic code it becomes


def number(q: ast.Quantity, dim: str, rule: str = "any") -> float:
    """The SI value of a quantity, checked against ``rule``."""
    try:
        x = to_si(q, dim)
    except UnitError as err:
        raise ValueProblem(str(err), q, hint=_unit_hint(dim), code="unit") from None
    if not abs(x) <= MAX_MAGNITUDE:
        raise ValueProblem(
            f"is out of range, got {format_value(q)}",
            q,
            hint=f"numbers in a mission stay within ±{MAX_MAGNITUDE:g} (SI units)",
        )
    test, wanted = RULES[rule]
    if not test(x):
        raise ValueProblem(f"must be {wanted}, got {format_value(q)}", q, hint=_angle_hint(q, dim))
    return x


def integer(q: ast.Quantity, rule: str = "any") -> int:
    if q.unit:
        raise ValueProblem(
            f"is a whole number and takes no unit, got {format_value(q)}", q, code="unit"
        )
    if q.magnitude != math.floor(q.magnitude):
        raise ValueProblem(f"must be a whole number, got {format_value(q)}", q)
    if rule != "seed" and not abs(q.magnitude) <= MAX_MAGNITUDE:
        raise ValueProblem(
            f"is out of range, got {format_value(q)}",
            q,
            hint=f"numbers in a mission stay within ±{MAX_MAGNITUDE:g}",
        )
    test, wanted = RULES[rule]
    if not test(q.magnitude):
        raise ValueProblem(f"must be {wanted}, got {format_value(q)}", q)
    return int(q.magnitude)


def convert(value: ast.Value, spec: Spec) -> Converted:
    """The value for a parameter of ``spec``; raises ValueProblem."""
    kind = spec.kind
    if isinstance(value, ast.Word) and value.text.lower() in ("nan", "inf", "infinity"):
        raise ValueProblem(f"{value.text!r} is not a finite number", value)
    if isinstance(value, ast.Expression):
        return _expression(value, spec)
    if kind == "number":
        if isinstance(value, ast.RampValue):
            if not spec.ramp:
                raise ValueProblem("cannot be a ramp (ramps move mode parameters only)", value)
            start = number(value.start, spec.dim, spec.rule)
            end = number(value.end, spec.dim, spec.rule)
            over = number(value.over, "time", "positive")
            return Ramp(start, end, over)
        return number(_quantity(value, "a number"), spec.dim, spec.rule)
    if kind == "integer":
        return integer(_quantity(value, "a whole number"), spec.rule)
    if kind == "bool":
        if isinstance(value, ast.Word) and value.text in BOOL_WORDS:
            return BOOL_WORDS[value.text]
        raise ValueProblem("is on or off", value, hint="write on, off, true or false")
    if kind == "choice":
        if isinstance(value, ast.Word) and value.text in spec.choices:
            return value.text
        text = format_value(value)
        hint = suggest(text, spec.choices) or "one of " + ", ".join(spec.choices)
        raise ValueProblem(f"must be {' or '.join(spec.choices)}, got {text}", value, hint=hint)
    if kind == "interval":
        if not isinstance(value, ast.Interval):
            raise ValueProblem("is a time window A..B", value, hint="e.g. 10s..12s")
        low = number(value.low, spec.dim, spec.rule)
        high = number(value.high, spec.dim, spec.rule)
        if high < low:
            raise ValueProblem("the window ends before it starts", value)
        return (low, high)
    if kind == "point":
        return point(value, with_heading=False)
    raise AssertionError(f"unknown parameter kind {kind!r}")  # a schema bug


def point(value: ast.Value, with_heading: bool = False) -> tuple[float, ...]:
    """``(x, y)`` in metres, or ``(x, y, heading)`` with heading in radians (default 0)."""
    if not isinstance(value, ast.Point):
        raise ValueProblem("is a point (x, y)", value)
    n = len(value.items)
    if n == 3 and not with_heading:
        raise ValueProblem("is a point (x, y) without a heading", value)
    x = number(value.items[0], "length")
    y = number(value.items[1], "length")
    if n == 3:
        return (x, y, number(value.items[2], "angle"))
    return (x, y, 0.0) if with_heading else (x, y)


def _expression(value: ast.Expression, spec: Spec) -> Converted:
    """A constant expression is its number; one of t only where the spec allows it."""
    if spec.kind != "number":
        raise ValueProblem("cannot be an expression", value)
    if timefn.uses_time(value.fn):
        if not spec.time_fn:
            raise ValueProblem(
                "cannot be a function of the time t",
                value,
                hint="only the leader's v and omega can; a mode parameter can be a ramp",
            )
        return value.fn
    x = float(timefn.evaluate(value.fn, 0.0))
    if not math.isfinite(x):
        raise ValueProblem(f"= {x} is not a finite number", value)
    return number(ast.Quantity(x, span=value.span), spec.dim, spec.rule)


def real(x: Converted) -> float:
    """A value converted for a number parameter, as a float (a ramp is not one)."""
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return float(x)
    raise TypeError(f"not a number: {x!r}")  # a caller asked a non-number spec for a number


def _quantity(value: ast.Value, what: str) -> ast.Quantity:
    if isinstance(value, ast.Quantity):
        return value
    raise ValueProblem(f"needs {what}, got {format_value(value)}", value)


def _unit_hint(dim: str) -> str | None:
    return None if dim == "none" else f"a bare number is in {SI_NAMES[dim]}"


def _angle_hint(q: ast.Quantity, dim: str) -> str | None:
    # 240 for a field of view is 240 radians: the degrees were most likely meant.
    if dim == "angle" and not q.unit and abs(q.magnitude) > 2 * math.pi:
        return f"a bare angle is in radians; did you mean {format_value(q)}deg?"
    return None
