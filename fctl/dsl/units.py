"""Units a mission may write, and conversion of a ``Quantity`` to SI for its dimension.

A bare number is already SI: metres, seconds, radians, Hz. A unit is glued to its number
(``25s``, ``120deg``, ``0.2m/s``); it must belong to the dimension the parameter has, so
``d0=2s`` is an error rather than two metres.
"""

from __future__ import annotations

import math
import re

from fctl.dsl.ast import Quantity

# Dimension names used by fctl.dsl.schema; "none" is a pure number (gains, weights,
# probabilities, counts), which takes no unit at all.
DIMENSIONS = (
    "length",
    "angle",
    "time",
    "rate",
    "speed",
    "angular_speed",
    "accel",
    "angular_accel",
    "none",
)

_DEG = math.pi / 180.0

# unit -> (dimension, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "m": ("length", 1.0),
    "cm": ("length", 0.01),
    "mm": ("length", 0.001),
    "rad": ("angle", 1.0),
    "deg": ("angle", _DEG),
    "s": ("time", 1.0),
    "ms": ("time", 0.001),
    "min": ("time", 60.0),
    "h": ("time", 3600.0),
    "Hz": ("rate", 1.0),
    "m/s": ("speed", 1.0),
    "cm/s": ("speed", 0.01),
    "mm/s": ("speed", 0.001),
    "rad/s": ("angular_speed", 1.0),
    "deg/s": ("angular_speed", _DEG),
    "m/s^2": ("accel", 1.0),
    "m/s2": ("accel", 1.0),
    "rad/s^2": ("angular_accel", 1.0),
    "rad/s2": ("angular_accel", 1.0),
    "deg/s^2": ("angular_accel", _DEG),
    "deg/s2": ("angular_accel", _DEG),
}

# What a bare number means, for messages ("a bare number is in metres").
SI_NAMES = {
    "length": "metres",
    "angle": "radians",
    "time": "seconds",
    "rate": "Hz",
    "speed": "m/s",
    "angular_speed": "rad/s",
    "accel": "m/s^2",
    "angular_accel": "rad/s^2",
    "none": "a pure number",
}

# No quantity in a mission is this large in SI; larger ones are typing mistakes, and refusing
# them keeps inf and integer overflow out of the simulator.
MAX_MAGNITUDE = 1e9
# Seeds are whole numbers up to 2^32 - 1 (numpy's SeedSequence takes any; the docs promise these).
MAX_WHOLE = 2**32 - 1


class UnitError(ValueError):
    """A unit that does not exist or does not fit the dimension; the message says which."""


def units_of(dim: str) -> list[str]:
    """The units that measure ``dim``."""
    return [u for u, (d, _) in UNITS.items() if d == dim]


def to_si(q: Quantity, dim: str) -> float:
    """The SI value of ``q`` as a ``dim``; raises UnitError when the unit does not fit."""
    if not q.unit:
        return q.magnitude
    if q.unit not in UNITS:
        raise UnitError(f"unknown unit {q.unit!r}")
    udim, factor = UNITS[q.unit]
    if dim == "none":
        raise UnitError(f"takes a pure number, not {q.unit!r}")
    if udim != dim:
        allowed = ", ".join(units_of(dim))
        raise UnitError(f"is {_a(dim)} ({allowed}), not {_a(udim)}")
    return q.magnitude * factor


def _a(dim: str) -> str:
    words = dim.replace("_", " ")
    return ("an " if words[0] in "aeiou" else "a ") + words


# A number glued to an optional unit, as a mission writes it (the QUANTITY terminal's shape).
_TEXT = re.compile(r"\s*([+-]?(?:\d+(?:\.\d+)?|\.\d+)(?:[eE][+-]?\d+)?)([A-Za-z]+(?:/[A-Za-z]+(?:\^?2)?)?)?\s*")


def si_from_text(text: str, dim: str) -> float:
    """The SI value of a number written with an optional unit (``300s``, ``5min``, ``80deg``,
    ``0.05``), as a mission writes it; UnitError for anything else or a non-finite number.

    For command-line options that take what a mission's parameter of ``dim`` takes.
    """
    match = _TEXT.fullmatch(text)
    if match is None:
        units = ", ".join(units_of(dim))
        raise UnitError(f"expected a number with an optional unit ({units}), got {text!r}")
    magnitude, unit = float(match.group(1)), match.group(2) or ""
    if not math.isfinite(magnitude):
        raise UnitError(f"{text!r} is not a finite number")
    if unit and unit not in UNITS:
        raise UnitError(f"unknown unit {unit!r} in {text!r} (units of {dim.replace('_', ' ')}: {', '.join(units_of(dim))})")
    try:
        return to_si(Quantity(magnitude, unit), dim)
    except UnitError as err:
        raise UnitError(f"{text!r} {err}") from None
