"""What the theory of the formation families predicts for a mission's graph: the decay rate of
every mode, in continuous time and under the control loop's zero-order hold, and what sampling
does to the bearing law's invariants. Pure numpy over ``fctl.scenario.links.Links``; docs/families.md
derives each result, and the tests check each against a direct simulation of its recursion.

- Consensus, u_i = k sum_j ((p_j - p_i) - (c_j - c_i)): the error e = p - c - mean(p - c)
  obeys e' = -k L e, so its part in the eigenspace of a Laplacian eigenvalue lambda decays at
  k lambda. Held for a control period dt, e_{n+1} = (I - k dt L) e_n: the part contracts by
  1 - k lambda dt a tick, the rate -ln(1 - k lambda dt) / dt, faster than k lambda (and no
  decay at all once k lambda dt >= 1: the part flips sign or grows).
- Distance, u_i = -k sum_j sigma_ij (p_i - p_j), sigma_ij = |p_i - p_j|^2 - d_ij^2: with R the
  rigidity matrix (row of link a-b: z^T at a, -z^T at b, z = p_a - p_b), sigma' = 2 R p' =
  -2k R R^T sigma; near the target shape R = R*, so sigma (and the distance errors, sigma /
  2d to first order) decays along the eigenvectors of R* R*^T at 2k mu for its nonzero
  eigenvalues mu; held, -ln(1 - 2k mu dt) / dt. A link error in the kernel of R*^T (a
  redundant link's) cannot be produced by any motion, so only nonzero mu are modes.
- Bearing, u_i = -k sum_j P(g_ij) g*_ij: link i-j gives i the term -k P(g_ij) g*_ij and j
  the term -k P(g_ji) g*_ji = +k P(g_ij) g*_ij (g_ji = -g_ij, the projection is even), so
  sum_i u_i = 0 whatever the positions: the centroid does not move, held or not. The scale
  s^2 = mean_i |p_i - pbar|^2 after a held tick is s^2 + 2 dt mean_i (p_i - pbar)^T u_i +
  dt^2 mean_i |u_i|^2; the middle term is -k/N sum over links (p_i - p_j)^T P(g_ij) g*_ij
  = 0 because p_i - p_j is along g_ij and P(g_ij) g_ij = 0. So continuous time keeps s, and
  each held tick adds exactly dt^2 mean_i |u_i|^2 to s^2: the scale only grows, by O(dt)
  over a whole convergence (``bearing_scale_growth``).

Typical use::

    for m in consensus_rates(links, n=6, k=0.5, dt=0.05):
        print(m.index, m.eigenvalue, m.continuous, m.sampled)

``fctl theory MISSION`` (or ``python -m fctl.graph.theory MISSION``) prints the table of a mission's links, gains and
control period, for the numbers of its ``expect`` clauses; for the bearing law also the scale
change that the held, noise-free recursion gives from the mission's start positions over its
duration (``held_scale_change``), the number of an ``expect scale change == ...`` clause.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.automaton.model import HybridAutomaton
from fctl.graph.rigidity import components
from fctl.scenario.links import Link, Links

FloatArray = NDArray[np.float64]

# Eigenvalues closer than this (relative to max(1, |lambda|)) are one eigenvalue: the ring's
# pairs agree to ~1e-15 in floating point, a real gap is far above it.
EIGEN_TOLERANCE = 1e-9


class TheoryError(ValueError):
    """A prediction the graph cannot give (no displacements, a robot without a desired position)."""


@dataclass(frozen=True)
class Eigenspace:
    """One distinct eigenvalue (ascending order, ``index`` from 1) and an orthonormal basis
    of its eigenspace, (N, multiplicity)."""

    index: int
    eigenvalue: float
    basis: FloatArray

    @property
    def multiplicity(self) -> int:
        return int(self.basis.shape[1])


@dataclass(frozen=True)
class ModeRate:
    """A mode's predicted decay: ``continuous`` (1/s) and ``sampled`` under zero-order hold
    at the control period (None when the held mode does not decay: gain x eigenvalue x dt >= 1)."""

    index: int
    eigenvalue: float
    multiplicity: int
    continuous: float
    sampled: float | None


def eigenspaces(matrix: FloatArray, tolerance: float = EIGEN_TOLERANCE) -> list[Eigenspace]:
    """The distinct eigenvalues of a symmetric matrix, ascending, each with its eigenspace."""
    values, vectors = np.linalg.eigh(np.asarray(matrix, dtype=float))
    out: list[Eigenspace] = []
    start = 0
    for i in range(1, len(values) + 1):
        if i == len(values) or values[i] - values[start] > tolerance * max(1.0, abs(values[start])):
            mean = float(np.mean(values[start:i]))
            out.append(Eigenspace(len(out) + 1, mean, vectors[:, start:i]))
            start = i
    return out


def laplacian_modes(links: Links, n: int) -> list[Eigenspace]:
    """The Laplacian's eigenspaces: mode 1 is lambda = 0 (the centroid direction of a
    connected graph), then each distinct nonzero eigenvalue (the ring of 6: 0, 1, 3, 4)."""
    modes = eigenspaces(links.laplacian(n))
    # The smallest eigenvalue of a Laplacian is 0 exactly; eigh gives it to ~1e-16.
    return [Eigenspace(1, 0.0, modes[0].basis), *modes[1:]] if modes else modes


def held_rate(continuous: float, dt: float) -> float | None:
    """The rate of x' = -a x under zero-order hold at period ``dt``: -ln(1 - a dt) / dt."""
    if dt <= 0.0:
        return continuous
    factor = 1.0 - continuous * dt
    # + 0.0: the rate of lambda = 0 is 0, not -0.
    return -math.log(factor) / dt + 0.0 if factor > 0.0 else None


def consensus_rates(links: Links, n: int, k: float, dt: float) -> list[ModeRate]:
    """Each Laplacian mode's rate k lambda and its held rate; mode 1 (lambda = 0) has rate 0."""
    return [
        ModeRate(m.index, m.eigenvalue, m.multiplicity, k * m.eigenvalue, held_rate(k * m.eigenvalue, dt))
        for m in laplacian_modes(links, n)
    ]


def rigidity_gram(positions: FloatArray, pairs: Sequence[tuple[int, int]]) -> FloatArray:
    """(2N, 2N) R^T R of ``fctl.graph.rigidity.rigidity_matrix``, summed link by link without
    building R (whose rows are as many as the links)."""
    p = np.asarray(positions, dtype=float)
    gram = np.zeros((2 * p.shape[0], 2 * p.shape[0]))
    for a, b in pairs:
        z = p[a] - p[b]
        block = np.outer(z, z)
        ia, ib = slice(2 * a, 2 * a + 2), slice(2 * b, 2 * b + 2)
        gram[ia, ia] += block
        gram[ib, ib] += block
        gram[ia, ib] -= block
        gram[ib, ia] -= block
    return gram


def distance_rates(links: Links, n: int, k: float, dt: float) -> list[ModeRate]:
    """The distance law's local rates 2k mu for the distinct nonzero eigenvalues mu of
    R* R*^T at the desired positions, numbered from 1 in ascending order."""
    # R R^T (a row per link) and R^T R (2N x 2N) have the same nonzero eigenvalues, with their
    # multiplicities; the second is bounded by the team, not by the number of links.
    gram = rigidity_gram(desired_positions(links, n), links.pairs())
    scale = max(1.0, float(np.max(np.abs(np.diag(gram))))) if gram.size else 1.0
    nonzero = [m for m in eigenspaces(gram) if m.eigenvalue > EIGEN_TOLERANCE * scale]
    return [
        ModeRate(i, m.eigenvalue, m.multiplicity, 2 * k * m.eigenvalue, held_rate(2 * k * m.eigenvalue, dt))
        for i, m in enumerate(nonzero, start=1)
    ]


def desired_positions(links: Links, n: int) -> FloatArray:
    """(N, 2) positions c whose differences are the links' displacements: the least-squares
    solution on the graph (mean zero) when the links with a displacement reach every robot,
    else the mission's shape. Raises TheoryError when neither determines every robot."""
    known = [k for k in links.resolved() if math.isfinite(k.dx) and math.isfinite(k.dy)]
    if known and len(components(n, [(k.a, k.b) for k in known])) == 1:
        # The normal equations of min sum |c_b - c_a - t_ab|^2: L c = B^T t, with L the
        # Laplacian of these links (N x N: bounded by the team, not by the links). Its null
        # space is the constant vector, so the minimum-norm solution has mean zero.
        laplacian = Links(tuple(Link(k.a, k.b) for k in known)).laplacian(n)
        rhs = np.zeros((n, 2))
        for k in known:
            rhs[k.b] += (k.dx, k.dy)
            rhs[k.a] -= (k.dx, k.dy)
        c = np.linalg.lstsq(laplacian, rhs, rcond=None)[0]
        return c - c.mean(axis=0)
    if links.shape is not None:
        return np.array(links.shape, dtype=float)
    raise TheoryError(
        "the links' displacements do not reach every robot and the mission gives no shape: "
        "the desired positions are not determined"
    )


def bearing_command(positions: FloatArray, links: Links, k: float) -> FloatArray:
    """(N, 2) the bearing law's command -k sum_j P(g_ij) g*_ij from exact bearings: the
    reference the scale prediction needs (the law itself is fctl.controllers.bearing)."""
    p = np.asarray(positions, dtype=float)
    u = np.zeros_like(p)
    for link in links.resolved():
        g = p[link.b] - p[link.a]
        g = g / np.linalg.norm(g)
        want = np.array([math.cos(link.bearing), math.sin(link.bearing)])
        term = -k * (want - g * (g @ want))
        u[link.a] += term
        u[link.b] -= term
    return u


def bearing_scale_growth(velocities: FloatArray, dt: float) -> FloatArray:
    """The increments of s^2 that zero-order hold adds, dt^2 mean_i |u_i|^2, for each held
    tick of (T, N, 2) commands (s^2 is invariant in continuous time)."""
    u = np.asarray(velocities, dtype=float)
    return dt**2 * np.mean(np.sum(u * u, axis=-1), axis=-1)


def held_bearing_run(start: FloatArray, links: Links, k: float, dt: float, ticks: int) -> FloatArray:
    """(ticks + 1, N, 2) positions of the noise-free held bearing law from ``start`` (N, 2):
    p_{n+1} = p_n + dt u(p_n), the recursion a kinematic run of omni robots integrates."""
    p = np.asarray(start, dtype=float)
    out = np.empty((ticks + 1, *p.shape))
    out[0] = p
    for n in range(ticks):
        p = p + dt * bearing_command(p, links, k)
        out[n + 1] = p
    return out


def held_scale_change(start: FloatArray, links: Links, k: float, dt: float, ticks: int) -> float:
    """s after ``ticks`` held ticks of the bearing law minus s at the start, m (s the RMS
    distance to the centroid): 0 in continuous time, > 0 held (each tick adds dt^2 mean|u|^2
    to s^2)."""
    p = np.asarray(start, dtype=float)
    s0 = _scale(p)
    for _ in range(ticks):  # the run is not kept: only its end is needed
        p = p + dt * bearing_command(p, links, k)
    return float(_scale(p) - s0)


def _scale(p: FloatArray) -> float:
    centred = p - p.mean(axis=0)
    return float(np.sqrt(np.mean(np.sum(centred * centred, axis=-1))))


# The held recursion costs a tick per link and tick: beyond this many, `fctl theory` says it
# did not integrate it rather than run for hours on a long mission of a large team.
MAX_HELD_WORK = 20_000_000


# ---- fctl theory MISSION -----------------------------------------------------

# The built-in laws of the families and the prediction of each (fctl/controllers/).
FAMILY_LAWS = ("consensus", "distance", "bearing")


def mission_gains(automaton: HybridAutomaton) -> dict[str, float]:
    """The gain ``k`` of every family law the automaton's modes use (the first mode that
    uses it), by law name."""
    gains: dict[str, float] = {}
    for mode in automaton.modes:
        for term in mode.terms:
            if term.behaviour in FAMILY_LAWS and term.behaviour not in gains:
                value = term.param("k")
                # A ramped gain has no one rate: reported as NaN rather than guessed.
                gains[term.behaviour] = float(value) if isinstance(value, (int, float)) else math.nan
    return gains


@dataclass(frozen=True)
class Start:
    """Where a mission's robots start, (N, 2), and how many control ticks it runs: for the
    predictions that integrate a law's recursion (the held bearing law's scale)."""

    positions: FloatArray
    ticks: int


def report(links: Links, n: int, gains: dict[str, float], dt: float, start: Start | None = None) -> str:
    """The table ``fctl theory`` prints: per law, each mode's rates (and,
    given the start, the held bearing law's scale change over the run)."""
    lines = [f"control period dt = {dt:g} s, {n} robots, {len(links.links)} links"]
    for law, k in gains.items():
        if law == "bearing":
            lines.append(
                f"bearing (k = {k:g}): centroid invariant (held too); scale invariant in continuous "
                "time, held: s^2 grows by dt^2 mean|u|^2 a tick"
            )
            if start is not None and math.isfinite(k) and start.ticks * len(links.links) > MAX_HELD_WORK:
                lines.append(
                    f"  scale change not integrated: {start.ticks} ticks x {len(links.links)} links is more "
                    f"than {MAX_HELD_WORK:,} link updates"
                )
            elif start is not None and math.isfinite(k):
                change = held_scale_change(start.positions, links, k, dt, start.ticks)
                lines.append(
                    f"  scale change over {start.ticks} held ticks from the start, noise-free: "
                    f"{change:.6g} m (continuous time: 0)"
                )
            continue
        rates = consensus_rates(links, n, k, dt) if law == "consensus" else distance_rates(links, n, k, dt)
        what = "Laplacian mode" if law == "consensus" else "rigidity mode"
        lines.append(f"{law} (k = {k:g}):")
        for m in rates:
            held = "does not decay when held" if m.sampled is None else f"{m.sampled:.6g}/s"
            lines.append(
                f"  {what} {m.index}: eigenvalue {m.eigenvalue:.6g} (x{m.multiplicity}), "
                f"continuous {m.continuous:.6g}/s, sampled {held}"
            )
    return "\n".join(lines)


if __name__ == "__main__":  # `python -m fctl.graph.theory MISSION`: the same as `fctl theory`
    from fctl.cli import main

    raise SystemExit(main(["theory", *__import__("sys").argv[1:]]))
