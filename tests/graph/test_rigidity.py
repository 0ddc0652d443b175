"""The graph maths of ``links`` (fctl.graph.rigidity): components, and distance and bearing
rigidity in the plane on the classic cases."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from fctl.graph.rigidity import (
    bearing_rigidity_matrix,
    bearing_rigidity_rank,
    bracing,
    components,
    generic_positions,
    needed_rank,
    rigidity_matrix,
    rigidity_rank,
)

TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]])
SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
CYCLE4 = [(0, 1), (1, 2), (2, 3), (3, 0)]
LINE3 = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])


def test_components_are_sorted_groups_ordered_by_their_smallest_robot() -> None:
    assert components(5, [(3, 1), (4, 2)]) == [[0], [1, 3], [2, 4]]
    assert components(3, [(0, 1), (1, 2)]) == [[0, 1, 2]]
    assert components(1, []) == [[0]]


def test_the_rigidity_matrix_holds_each_links_difference_with_opposite_signs() -> None:
    m = rigidity_matrix(TRIANGLE, [(0, 1)])
    np.testing.assert_array_equal(m, [[-1.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    # Translations and the rotation keep every distance: they are in the kernel.
    m = rigidity_matrix(SQUARE, CYCLE4)
    rotation = np.stack([-SQUARE[:, 1], SQUARE[:, 0]], axis=1).ravel()
    for v in (np.tile([1.0, 0.0], 4), np.tile([0.0, 1.0], 4), rotation):
        np.testing.assert_allclose(m @ v, 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("positions", "pairs", "rank", "rigid"),
    [
        (TRIANGLE, [(0, 1), (1, 2), (2, 0)], 3, True),
        (SQUARE, CYCLE4, 4, False),
        (SQUARE, [*CYCLE4, (0, 2)], 5, True),
        (SQUARE, [*CYCLE4, (0, 2), (1, 3)], 5, True),
        (LINE3, [(0, 1), (1, 2), (0, 2)], 2, False),  # a flat triangle flexes
        (TRIANGLE[:2], [(0, 1)], 1, True),
    ],
    ids=["triangle", "square", "braced-square", "complete-square", "collinear-triangle", "two-robots"],
)
def test_distance_rigidity_of_the_classic_cases(positions: np.ndarray, pairs: list[tuple[int, int]], rank: int, rigid: bool) -> None:
    assert rigidity_rank(positions, pairs) == rank
    assert (rank == needed_rank(len(positions))) is rigid


def test_the_bearing_rigidity_matrix_keeps_translation_and_scaling_in_its_kernel() -> None:
    m = bearing_rigidity_matrix(TRIANGLE, [(0, 1), (1, 2), (2, 0)])
    centred = (TRIANGLE - TRIANGLE.mean(axis=0)).ravel()
    for v in (np.tile([1.0, 0.0], 3), np.tile([0.0, 1.0], 3), centred):
        np.testing.assert_allclose(m @ v, 0.0, atol=1e-12)
    # A rotation changes the bearings: it is not in the kernel.
    rotation = np.stack([-TRIANGLE[:, 1], TRIANGLE[:, 0]], axis=1).ravel()
    assert np.linalg.norm(m @ rotation) > 0.1


@pytest.mark.parametrize(
    ("positions", "pairs", "rigid"),
    [
        (TRIANGLE, [(0, 1), (1, 2), (2, 0)], True),
        (SQUARE, CYCLE4, False),
        (SQUARE, [*CYCLE4, (1, 3)], True),
        (LINE3, [(0, 1), (1, 2)], False),  # the middle robot slides along the line
        (LINE3, [(0, 1), (1, 2), (0, 2)], False),
        (TRIANGLE, [(0, 1), (1, 2)], False),  # a path of 3 off a line bends
    ],
    ids=["triangle", "square", "braced-square", "collinear-path", "collinear-triangle", "bent-path"],
)
def test_bearing_rigidity_of_known_cases(positions: np.ndarray, pairs: list[tuple[int, int]], rigid: bool) -> None:
    assert (bearing_rigidity_rank(positions, pairs) == needed_rank(len(positions))) is rigid


def test_a_bearing_between_robots_at_one_point_is_refused() -> None:
    with pytest.raises(ValueError, match="same position"):
        bearing_rigidity_matrix([[0.0, 0.0], [0.0, 0.0]], [(0, 1)])


def test_in_the_plane_bearing_and_distance_rigidity_agree_on_random_formations() -> None:
    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(2, 7))
        positions = rng.uniform(-1.0, 1.0, size=(n, 2))
        every = list(itertools.combinations(range(n), 2))
        pairs = [every[i] for i in rng.choice(len(every), int(rng.integers(1, len(every) + 1)), replace=False)]
        need = needed_rank(n)
        assert (rigidity_rank(positions, pairs) == need) == (bearing_rigidity_rank(positions, pairs) == need)


def test_bracing_names_the_first_link_that_raises_the_rank() -> None:
    assert bracing(SQUARE, CYCLE4, rigidity_rank) == (0, 2)
    assert bracing(LINE3, [(0, 1), (1, 2), (0, 2)], rigidity_rank) is None


def test_generic_positions_are_a_fixed_draw() -> None:
    np.testing.assert_array_equal(generic_positions(5), generic_positions(5))
    assert generic_positions(5).shape == (5, 2)
    assert needed_rank(1) == 0 and needed_rank(4) == 5
