"""Commands given through the Python API (``Simulation.step``, the envs' actions) as float arrays.

numpy converts almost anything to float: ``"1.5"`` silently, ``True`` as 1.0, a complex number
with a warning or a bare TypeError, a string like ``"ab"`` with a ValueError that names nothing.
These functions take real numbers only (Python or numpy ints and floats, arrays of them) and
refuse the rest with a ``ParameterError`` naming the argument. What the values mean (NaN lets the
automaton decide, saturation of large ones) is the caller's business.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl.errors import ParameterError
from fctl.geometry import FloatArray

REAL_KINDS = "iuf"  # numpy dtype kinds of real numbers (bool "b" and complex "c" are not)


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def real_array(value: Any, name: str, what: str) -> FloatArray:
    """``value`` as a float array, if it holds real numbers only; ``what`` describes it."""
    if isinstance(value, (str, bytes, Mapping)):
        raise ParameterError(name, f"{what} must be real numbers, got {_describe(value)}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting, objects numpy cannot hold in an array
        raise ParameterError(name, f"{what} must be real numbers, got {_describe(value)}") from None
    if arr.dtype.kind == "O":
        flat = arr.reshape(-1)
        if not all(isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in flat):
            raise ParameterError(name, f"{what} must be real numbers, got {_describe(value)}")
        return np.array(flat.tolist(), dtype=float).reshape(arr.shape)
    if arr.dtype.kind not in REAL_KINDS:
        raise ParameterError(name, f"{what} must be real numbers, got {_describe(value)} ({arr.dtype.name} values)")
    return arr.astype(float)


def command_pair(value: Any, name: str, who: str) -> FloatArray:
    """One robot's ``(v, omega)``, shape (2,); ``who`` names the robot in the message."""
    pair = real_array(value, name, f"{who}'s (v, omega)").reshape(-1)
    if pair.shape != (2,):
        raise ParameterError(name, f"{who}: give (v, omega), two numbers, got {_describe(value)}")
    return pair


def command_triple(value: Any, name: str, who: str) -> FloatArray:
    """One holonomic robot's ``(v, omega)`` or ``(v, omega, vy)``, shape (3,): vy (the lateral
    speed, to the left) NaN, for the automaton to decide, when only (v, omega) is given."""
    values = real_array(value, name, f"{who}'s (v, omega, vy)").reshape(-1)
    if values.shape == (2,):
        return np.append(values, np.nan)
    if values.shape != (3,):
        raise ParameterError(name, f"{who}: give (v, omega) or (v, omega, vy), two or three numbers, got {_describe(value)}")
    return values


def robot_id(key: Any, n: int, name: str) -> int:
    """A robot id of a team of ``n`` (numbered from 1), as a Python int."""
    if isinstance(key, (bool, np.bool_)) or not isinstance(key, (int, np.integer)) or not 1 <= int(key) <= n:
        raise ParameterError(name, f"robot ids count from 1 to {n}, got {key!r}")
    return int(key)
