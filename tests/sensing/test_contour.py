"""Contour fitting and alpha against analytic walls (no simulator)."""

import numpy as np
import pytest

from fctl.sensing.contour import contour_alpha, fan_angles

ANGLES = fan_angles(16, np.pi)


def _wall_scan(heading, distance, rng=1.5, noise=0.0, seed=0):
    """A robot at the origin facing ``heading``; an infinite wall y = distance (obstacle above)."""
    world = heading + ANGLES
    with np.errstate(divide="ignore"):
        r = np.where(np.sin(world) > 1e-9, distance / np.sin(world), np.inf)
    hit = r <= rng
    r = np.where(hit, r, rng) + noise * np.random.default_rng(seed).standard_normal(len(r))
    return r[None, :], hit[None, :]


# The wall's tangent with the obstacle on its left points along +x: theta0 = 0, alpha = heading.
@pytest.mark.parametrize("heading", [np.pi / 2, 1.2, 1.9, 0.25, 2.9, -0.3, 2 * np.pi - 0.5], ids=lambda h: f"phi={h:.2f}")
def test_alpha_is_heading_minus_contour_orientation(heading):
    r, hit = _wall_scan(heading, 0.8)
    alpha, seen = contour_alpha(ANGLES, r, hit)
    assert seen[0]
    assert alpha[0] == pytest.approx(np.mod(heading, 2 * np.pi), abs=1e-9)


def test_alpha_with_range_noise_stays_close():
    errs = []
    for seed in range(20):
        r, hit = _wall_scan(1.3, 0.7, noise=0.01, seed=seed)
        alpha, _ = contour_alpha(ANGLES, r, hit)
        errs.append(np.angle(np.exp(1j * (alpha[0] - 1.3))))
    assert np.max(np.abs(errs)) < np.deg2rad(6)


def test_nothing_seen_gives_no_contour():
    r = np.full((2, 16), 1.5)
    alpha, seen = contour_alpha(ANGLES, r, np.zeros((2, 16), bool))
    assert not seen.any() and np.all(alpha == 0)


def test_corner_splits_the_contour_and_the_heading_piece_is_used():
    # Robot at origin heading +y; wall y = 0.8 for x < 0.3, then a wall x = 0.3 for y < 0.8
    # (an inside corner). The heading ray meets the y = 0.8 piece.
    rays = fan_angles(32, np.pi)
    world = np.pi / 2 + rays
    d = np.full(32, np.inf)
    c, s = np.cos(world), np.sin(world)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_top = np.where(s > 1e-9, 0.8 / s, np.inf)
        x_top = t_top * c
        t_top = np.where(x_top < 0.3, t_top, np.inf)
        t_side = np.where(c > 1e-9, 0.3 / c, np.inf)
        y_side = t_side * s
        t_side = np.where(y_side < 0.8, t_side, np.inf)
    d = np.minimum(t_top, t_side)
    hit = d <= 1.5
    alpha, seen = contour_alpha(rays, np.where(hit, d, 1.5)[None], hit[None])
    assert seen[0]
    assert alpha[0] == pytest.approx(np.pi / 2, abs=np.deg2rad(3))


def test_a_single_hit_is_taken_as_a_contour_square_to_its_ray():
    r = np.full((1, 16), 1.5)
    hit = np.zeros((1, 16), bool)
    r[0, 8], hit[0, 8] = 0.9, True  # the ray at +6 degrees
    alpha, seen = contour_alpha(ANGLES, r, hit)
    assert seen[0]
    assert alpha[0] == pytest.approx(np.pi / 2 - ANGLES[8])
