"""Functions of time written in a mission, as a small expression tree evaluated with numpy.

``omega = 0.3*sin(0.1*t)`` reaches the simulation as ``Call("sin", (BinOp("*", Num(0.1), Time()),))``
under a ``BinOp``; ``evaluate(expr, t)`` computes it for a float or an array of times. Nothing
is ever handed to Python's ``eval``: the tree holds numbers, the variable ``t``, the four
operators, comparisons (only as the condition of ``if``) and the functions of ``FUNCTIONS``,
so a mission can compute nothing else. The tree is frozen and picklable (it travels inside a
Scenario to batch workers).

Typical use::

    expr = BinOp("*", Num(0.3), Call("sin", (BinOp("*", Num(0.1), Time()),)))
    evaluate(expr, 5.0)                 # 0.3 sin(0.5)
    evaluate(expr, np.arange(0, 10, 0.05))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Scalar = float | np.ndarray[Any, np.dtype[np.float64]]


@dataclass(frozen=True)
class Num:
    """A number, SI; ``text`` is how the mission wrote it (``30deg``), for the formatter."""

    value: float
    text: str


@dataclass(frozen=True)
class Time:
    """The mission time t, in seconds."""


@dataclass(frozen=True)
class Neg:
    arg: Expr


@dataclass(frozen=True)
class BinOp:
    op: str  # + - * /
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Compare:
    op: str  # < <= > >= ==
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Call:
    name: str
    args: tuple[Expr, ...]


Expr = Num | Time | Neg | BinOp | Compare | Call


def _if(cond: Scalar, a: Scalar, b: Scalar) -> Scalar:
    return np.where(np.asarray(cond) != 0.0, a, b)


def _step(x: Scalar) -> Scalar:
    return np.where(np.asarray(x) >= 0.0, 1.0, 0.0)


# name -> (fewest arguments, most arguments or None for any, function)
FUNCTIONS: dict[str, tuple[int, int | None, Callable[..., Scalar]]] = {
    "sin": (1, 1, np.sin),
    "cos": (1, 1, np.cos),
    "tan": (1, 1, np.tan),
    "exp": (1, 1, np.exp),
    "log": (1, 1, np.log),  # natural; e.g. a sampled law's rate -log(1 - k*dt)/dt
    "sqrt": (1, 1, np.sqrt),
    "abs": (1, 1, np.abs),
    "min": (2, None, lambda *a: np.minimum.reduce(np.broadcast_arrays(*a))),
    "max": (2, None, lambda *a: np.maximum.reduce(np.broadcast_arrays(*a))),
    # Piecewise by time: if(t < 20s, 0.1, 0.05); step(t - 20s) is 0 before 20 s, 1 from then.
    "if": (3, 3, _if),
    "step": (1, 1, _step),
}

_BINARY: dict[str, Callable[[Scalar, Scalar], Scalar]] = {
    "+": np.add,
    "-": np.subtract,
    "*": np.multiply,
    "/": np.divide,
}
_COMPARE: dict[str, Callable[[Scalar, Scalar], Any]] = {
    "<": np.less,
    "<=": np.less_equal,
    ">": np.greater,
    ">=": np.greater_equal,
    "==": np.equal,
}


def evaluate(expr: Expr, t: Scalar) -> Scalar:
    """The value of ``expr`` at time(s) ``t``: a float for a float, an array for an array.

    Non-finite results (``sqrt(-1)``, ``1/0``) come back as NaN or inf, without a warning;
    ``fctl check`` samples every control tick and refuses them.
    """
    with np.errstate(all="ignore"):
        out = _eval(expr, t)
    if isinstance(t, np.ndarray):
        return np.broadcast_to(np.asarray(out, dtype=float), t.shape).copy()
    return float(out)


def _eval(e: Expr, t: Scalar) -> Scalar:
    if isinstance(e, Num):
        return e.value
    if isinstance(e, Time):
        return t
    if isinstance(e, Neg):
        return np.negative(_eval(e.arg, t))
    if isinstance(e, BinOp):
        return _BINARY[e.op](_eval(e.left, t), _eval(e.right, t))
    if isinstance(e, Compare):
        return np.asarray(_COMPARE[e.op](_eval(e.left, t), _eval(e.right, t)), dtype=float)
    return FUNCTIONS[e.name][2](*(_eval(a, t) for a in e.args))


def uses_time(expr: Expr) -> bool:
    """Whether ``expr`` depends on t (a constant expression is a plain number)."""
    if isinstance(expr, Time):
        return True
    if isinstance(expr, Neg):
        return uses_time(expr.arg)
    if isinstance(expr, (BinOp, Compare)):
        return uses_time(expr.left) or uses_time(expr.right)
    if isinstance(expr, Call):
        return any(uses_time(a) for a in expr.args)
    return False


# Binding strength, for the fewest parentheses that keep the meaning.
_STRENGTH = {"compare": 0, "+": 1, "-": 1, "*": 2, "/": 2, "neg": 3, "atom": 4}


def format_expr(expr: Expr) -> str:
    """The canonical text of ``expr``: ``0.3*sin(0.1*t)``, ``if(t < 20s, 0.1, -0.05)``."""
    return _fmt(expr)[0]


def _fmt(e: Expr) -> tuple[str, int]:
    if isinstance(e, Num):
        return e.text, _STRENGTH["atom"] if not e.text.startswith("-") else _STRENGTH["neg"]
    if isinstance(e, Time):
        return "t", _STRENGTH["atom"]
    if isinstance(e, Neg):
        text, s = _fmt(e.arg)
        return "-" + (text if s >= _STRENGTH["neg"] else f"({text})"), _STRENGTH["neg"]
    if isinstance(e, Compare):
        return f"{_fmt(e.left)[0]} {e.op} {_fmt(e.right)[0]}", _STRENGTH["compare"]
    if isinstance(e, BinOp):
        strength = _STRENGTH[e.op]
        left, ls = _fmt(e.left)
        right, rs = _fmt(e.right)
        if ls < strength:
            left = f"({left})"
        # a - (b - c), a / (b * c): the right operand of the same strength needs parentheses.
        if rs < strength or (rs == strength and e.op in "-/"):
            right = f"({right})"
        if e.op in "+-":
            return f"{left} {e.op} {right}", strength
        return f"{left}{e.op}{right}", strength
    return f"{e.name}(" + ", ".join(_fmt(a)[0] for a in e.args) + ")", _STRENGTH["atom"]
