"""A mission's interaction graph: its ``links`` and ``shape`` statements as the model's
``fctl.scenario.links.Links``.

A named graph resolves to explicit links here, so a run only ever sees pairs: ``ring`` is
1-2, 2-3, ..., N-1; ``complete`` every pair i < j; ``within R`` every pair whose START
positions (the team's compiled poses) are at most R apart, a static graph fixed before the
run, not one that follows the robots. A named graph's parameters apply to each of its links.
Robots count from 1 in the text and from 0 in the model.

Typical use (on a checked mission)::

    links = mission_links(mission, [pose for pose, _ in team_poses(mission, world)])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from fctl.dsl import ast
from fctl.dsl.schema import LINK_SPECS
from fctl.dsl.structure import first
from fctl.dsl.values import convert, integer, number, point, real
from fctl.scenario.links import Link, Links

# ``within R`` takes a pair at distance R (a line of spacing 0.8 and ``within 0.8m``), whatever
# the rounding of the start poses' trigonometry.
WITHIN_SLACK = 1e-9


@dataclass(frozen=True)
class WrittenLink:
    """One link as the mission gives it: 0-based robots, the parameters that apply to it (its
    own, or its named graph's) and the node to blame for it."""

    a: int
    b: int
    params: tuple[ast.Param, ...]
    node: ast.Node

    @property
    def label(self) -> str:
        return f"{self.a + 1}-{self.b + 1}"


def written_links(stmt: ast.LinksStmt, n: int, starts: Sequence[Sequence[float]]) -> list[WrittenLink]:
    """The links of a checked statement; ``starts``: the robots' start (x, y, ...), read by
    ``within`` only."""
    if stmt.graph is None:
        return [WrittenLink(integer(k.a) - 1, integer(k.b) - 1, k.params, k) for k in stmt.links]
    kind = stmt.graph.text
    if kind == "ring":
        pairs = [(i, (i + 1) % n) for i in range(n)] if n >= 3 else []
    elif kind == "complete":
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    else:
        assert stmt.radius is not None  # the grammar gives 'within' its radius
        radius = number(stmt.radius, "length") + WITHIN_SLACK
        pairs = [
            (i, j)
            for i in range(n)
            for j in range(i + 1, n)
            if math.hypot(starts[j][0] - starts[i][0], starts[j][1] - starts[i][1]) <= radius
        ]
    return [WrittenLink(i, j, stmt.params, stmt) for i, j in pairs]


def link_values(params: Sequence[ast.Param]) -> dict[str, float]:
    """A link's written dx, dy, d, bearing in SI (checked names and values)."""
    return {p.name: real(convert(p.value, LINK_SPECS[p.name])) for p in params}


def shape_of(mission: ast.Mission) -> tuple[tuple[float, float], ...] | None:
    """The desired positions of ``shape at ...``, or None without one."""
    stmt = first(mission, ast.ShapeStmt)
    if stmt is None:
        return None
    return tuple((xy[0], xy[1]) for xy in (point(p) for p in stmt.points))


def mission_links(mission: ast.Mission, starts: Sequence[Sequence[float]]) -> Links | None:
    """The interaction graph of a checked mission, None without a ``links`` statement."""
    stmt = first(mission, ast.LinksStmt)
    if stmt is None:
        return None
    links = tuple(
        Link(w.a, w.b, **link_values(w.params)) for w in written_links(stmt, len(starts), starts)
    )
    return Links(links, shape_of(mission))
