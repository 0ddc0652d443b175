"""The maths of an interaction graph in the plane: its connected components, and whether a
formation on it is infinitesimally rigid (by distances) or infinitesimally bearing rigid.

Pure functions of 0-based robot indices, links as pairs (i, j) and positions as an (N, 2)
array. ``fctl check`` uses them to refuse a graph a formation family's law cannot work on
(``fctl.dsl.check_links``).

- The rigidity matrix R has a row per link (i, j): (p_i - p_j)^T in robot i's two columns,
  (p_j - p_i)^T in robot j's. R v = 0 for every velocity v that keeps each linked distance to
  first order; translations and the rotation always do, so rank R <= 2N - 3, and the formation
  is infinitesimally rigid when rank R = 2N - 3 (N >= 2).
- The bearing rigidity matrix has a 2-row block per link: P(g_ij) / |p_j - p_i| in robot j's
  columns and its negative in robot i's, with g_ij the unit vector from i to j and P(x) =
  I - x x^T. Its kernel holds the velocities that keep every linked bearing: translations and
  the scaling about the centroid, so its rank is at most 2N - 3 too, with equality for an
  infinitesimally bearing-rigid formation. (In the plane the two notions agree, Zhao and
  Zelazo 2016, tested on random formations in tests/graph; each law is checked by its own.)
- A graph alone is (generically) rigid when a formation on it at generic positions is:
  ``generic_positions`` draws them from a fixed seed, so the answer is the same every run.

Typical use::

    pairs = [(0, 1), (1, 2), (2, 0)]
    rank = matrix_rank(rigidity_matrix(shape, pairs))
    if rank < needed_rank(3): ...
    components(4, [(0, 1), (2, 3)])   # [[0, 1], [2, 3]]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
Pairs = Sequence[tuple[int, int]]

# The seed of the generic positions: any fixed one will do (a random draw is generic with
# probability 1); fixed so that ``fctl check`` says the same every time.
GENERIC_SEED = 19


def components(n: int, pairs: Pairs) -> list[list[int]]:
    """The connected components of the graph on robots 0..n-1, each sorted, ordered by their
    smallest robot."""
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in pairs:
        a, b = root(i), root(j)
        if a != b:
            parent[max(a, b)] = min(a, b)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    return sorted(groups.values())


def needed_rank(n: int) -> int:
    """The rank of the (bearing) rigidity matrix of a rigid formation of ``n`` robots: 2N - 3
    (0 for a single robot)."""
    return max(2 * n - 3, 0)


def rigidity_matrix(positions: ArrayLike, pairs: Pairs) -> FloatArray:
    """The (M, 2N) rigidity matrix of the formation ``positions`` (N, 2) on ``pairs``."""
    p = np.asarray(positions, dtype=float)
    out = np.zeros((len(pairs), 2 * len(p)))
    for row, (i, j) in enumerate(pairs):
        e = p[i] - p[j]
        out[row, 2 * i : 2 * i + 2] = e
        out[row, 2 * j : 2 * j + 2] = -e
    return out


def bearing_rigidity_matrix(positions: ArrayLike, pairs: Pairs) -> FloatArray:
    """The (2M, 2N) bearing rigidity matrix of ``positions`` (N, 2) on ``pairs``; every linked
    pair must be apart (a bearing between coincident robots is undefined: ValueError)."""
    p = np.asarray(positions, dtype=float)
    out = np.zeros((2 * len(pairs), 2 * len(p)))
    for row, (i, j) in enumerate(pairs):
        e = p[j] - p[i]
        length = float(np.hypot(e[0], e[1]))
        if length == 0.0:
            raise ValueError(f"robots {i} and {j} are linked at the same position: no bearing")
        g = e / length
        block = (np.eye(2) - np.outer(g, g)) / length
        out[2 * row : 2 * row + 2, 2 * j : 2 * j + 2] = block
        out[2 * row : 2 * row + 2, 2 * i : 2 * i + 2] = -block
    return out


def matrix_rank(matrix: FloatArray) -> int:
    """The numerical rank (singular values above numpy's default relative tolerance)."""
    return int(np.linalg.matrix_rank(matrix)) if matrix.size else 0


def rigidity_rank(positions: ArrayLike, pairs: Pairs) -> int:
    return matrix_rank(rigidity_matrix(positions, pairs))


def bearing_rigidity_rank(positions: ArrayLike, pairs: Pairs) -> int:
    return matrix_rank(bearing_rigidity_matrix(positions, pairs))


def generic_positions(n: int, seed: int = GENERIC_SEED) -> FloatArray:
    """``n`` positions in the unit square with no special alignment (a fixed draw)."""
    return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, 2))


def bracing(
    positions: ArrayLike, pairs: Pairs, rank_of: Callable[[ArrayLike, Pairs], int]
) -> tuple[int, int] | None:
    """The first pair (i < j, in order) not yet linked whose link raises ``rank_of``; None when
    none does. What ``fctl check`` suggests adding to a formation that is not rigid."""
    p = np.asarray(positions, dtype=float)
    linked = {frozenset(k) for k in pairs}
    base = rank_of(p, pairs)
    for i in range(len(p)):
        for j in range(i + 1, len(p)):
            if frozenset((i, j)) in linked or not np.any(p[i] != p[j]):
                continue
            if rank_of(p, [*pairs, (i, j)]) > base:
                return (i, j)
    return None
