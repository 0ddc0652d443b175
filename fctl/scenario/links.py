"""The interaction graph of a team: undirected links between robots, each with what its two ends
should hold (a displacement, a distance, a bearing), for the formation-control families beyond
the paper's leader-follower tree (``fctl.controllers.consensus``, ``distance``, ``bearing_only``).

A mission writes it with ``links`` (``links 1-2, 2-3, 3-1``, ``links ring``, ``links complete``,
``links within 2m``) and, optionally, ``shape at (x, y), ...``: the desired positions c of the
robots, from which every link's parameters follow unless the link gives its own. The compiler
resolves named graphs into explicit links; a run sees only ``Links``.

Conventions (world frame, SI): link ``a-b`` asks for the displacement c_b - c_a = (dx, dy), the
distance d = |c_b - c_a| and the bearing of b seen from a, the angle of c_b - c_a. The same link
seen from b is the opposite displacement and bearing. ``LinkTable`` spreads them over dense
(N, N) arrays, entry [i, j] from robot i to robot j, which is what a vectorised law reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# Bounds on what a mission's graph may allocate. A team with links holds dense (N, N) tables
# (``LinkTable``, and the (N, N) readings its laws read): 2,000 robots are 4e6 entries, 32 MB,
# an array. A graph of 500,000 links is the complete graph of 1,000 robots. (Issue 21's
# swarm backend is where sparse links belong.)
MAX_LINKED_ROBOTS = 2_000
MAX_LINKS = 500_000
# What a link may ask for (``Link``'s values, a link law's ``register_law(links=...)``).
LINK_VALUES = ("dx", "dy", "d", "bearing")


@dataclass(frozen=True)
class Link:
    """One undirected link between robots ``a`` and ``b`` (0-based), with the parameters the
    mission gave it; None: taken from the shape (``Links.resolved``)."""

    a: int
    b: int
    dx: float | None = None
    dy: float | None = None
    d: float | None = None
    bearing: float | None = None


@dataclass(frozen=True)
class ResolvedLink:
    """A link's parameters once the shape has filled what the link left out; NaN: unknown (no
    shape and nothing written), which ``fctl check`` reports for a law that needs it."""

    a: int
    b: int
    dx: float
    dy: float
    d: float
    bearing: float


@dataclass(frozen=True)
class Links:
    """The graph (every link once) and the desired positions, if the mission gave them."""

    links: tuple[Link, ...]
    shape: tuple[tuple[float, float], ...] | None = None

    def pairs(self) -> list[tuple[int, int]]:
        return [(k.a, k.b) for k in self.links]

    def resolved(self) -> tuple[ResolvedLink, ...]:
        """Each link's (dx, dy, d, bearing): its own values, else the shape's."""
        return tuple(_resolve(k, self.shape) for k in self.links)

    def table(self, n: int) -> LinkTable:
        """The links as dense (N, N) arrays (``LinkTable``)."""
        linked = np.zeros((n, n), dtype=bool)
        dx, dy, d = (np.full((n, n), np.nan) for _ in range(3))
        gx, gy = np.full((n, n), np.nan), np.full((n, n), np.nan)
        for k in self.resolved():
            for i, j, sign in ((k.a, k.b, 1.0), (k.b, k.a, -1.0)):
                linked[i, j] = True
                dx[i, j], dy[i, j], d[i, j] = sign * k.dx, sign * k.dy, k.d
                gx[i, j], gy[i, j] = sign * math.cos(k.bearing), sign * math.sin(k.bearing)
        for a in (linked, dx, dy, d, gx, gy):
            a.setflags(write=False)
        return LinkTable(linked=linked, dx=dx, dy=dy, d=d, gx=gx, gy=gy)

    def laplacian(self, n: int) -> FloatArray:
        """The graph Laplacian L = D - A (unweighted, symmetric)."""
        a = np.zeros((n, n))
        for i, j in self.pairs():
            a[i, j] = a[j, i] = 1.0
        return np.diag(a.sum(axis=1)) - a


@dataclass(frozen=True)
class LinkTable:
    """The interaction graph as dense (N, N) arrays; entry [i, j] is robot i's link to robot j.

    ``linked`` is symmetric and False on the diagonal. ``dx``, ``dy``: the desired displacement
    c_j - c_i (antisymmetric); ``d``: the desired distance (symmetric); ``gx``, ``gy``: the
    desired bearing of j from i as a unit vector (antisymmetric). All in the world frame, NaN
    where there is no link or the value is unknown. Read-only.
    """

    linked: BoolArray
    dx: FloatArray
    dy: FloatArray
    d: FloatArray
    gx: FloatArray
    gy: FloatArray


def _resolve(k: Link, shape: tuple[tuple[float, float], ...] | None) -> ResolvedLink:
    nan = math.nan
    sx, sy = (shape[k.b][0] - shape[k.a][0], shape[k.b][1] - shape[k.a][1]) if shape else (nan, nan)
    if k.dx is not None and k.dy is not None:
        dx, dy = k.dx, k.dy
    elif k.d is not None and k.bearing is not None:
        dx, dy = k.d * math.cos(k.bearing), k.d * math.sin(k.bearing)
    else:
        dx, dy = sx, sy
    d = k.d if k.d is not None else math.hypot(dx, dy)
    bearing = k.bearing if k.bearing is not None else (math.atan2(dy, dx) if math.hypot(dx, dy) > 0 else nan)
    return ResolvedLink(k.a, k.b, dx, dy, d, bearing)
