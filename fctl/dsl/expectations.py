"""The expectations a mission states about its run (its ``expect`` clauses), as data.

The compiler (``fctl.dsl.compile``) builds them; ``fctl.expect.evaluate`` judges them on a run
directory, and its docstring says what each metric means. Every type carries its clause's name
as written and ``where``, the clause's path:line:col.
"""

from __future__ import annotations

from dataclasses import dataclass

from fctl.scenario import timefn


@dataclass(frozen=True)
class Bound:
    """``metric op value``: a count, or every sample of a signal, within a bound."""

    name: str
    metric: str
    op: str
    value: float
    robot: int | None = None  # 1-based id; None: every follower (error) or every robot
    after: float = 0.0
    where: str = ""  # path:line:col of the clause
    fn: timefn.Expr | None = None  # the bound as a function of t (then ``value`` is unused)
    tolerance: float = 0.0  # of "==": absolute, or a fraction of |bound| when ``relative``
    relative: bool = False
    until: float | None = None  # the window's end (``over after..until``); None: the run's end
    index: int | None = None  # the K of ``laplacian mode K``


@dataclass(frozen=True)
class Decay:
    """``METRIC decays at rate R +- TOL over start..end``: the fitted rate of every follower in
    scope (or of ``robot``) within the tolerance of ``rate`` (1/s); ``metric`` is ``error`` or
    one of the formation families' measures that converge (``fctl.expect`` says which)."""

    name: str
    rate: float
    start: float
    end: float
    tolerance: float
    relative: bool = True
    robot: int | None = None
    where: str = ""
    metric: str = "error"
    index: int | None = None  # the K of ``laplacian mode K``


@dataclass(frozen=True)
class ModeAt:
    """At time ``t`` every robot (or robot ``robot``) is in one of ``modes``."""

    name: str
    modes: tuple[str, ...]
    t: float
    robot: int | None = None
    where: str = ""


@dataclass(frozen=True)
class Complete:
    """The run reached its duration (summary.json ``complete``)."""

    name: str
    where: str = ""


Expectation = Bound | Decay | ModeAt | Complete
