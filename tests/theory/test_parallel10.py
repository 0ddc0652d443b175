"""Proposition 2 (parallel tracking by eq. (10)) reproduced in simulation, and its linearisation.

Linearised about (d0, pi/2, 0) behind a straight target at v_T (docs/paper-notes.md):

    Delta d' = -v_T gamma,  Delta beta' = -c4 Delta d - (c3 + c2/d0) Delta beta + c5 gamma,
    gamma' = c4 Delta d + c3 Delta beta - c5 gamma,

characteristic polynomial s^3 + (c3 + c5 + c2/d0) s^2 + (c2 c5/d0 + v_T c4) s + v_T c4 c2/d0.
With c2 = 0, (Delta beta + gamma)' = 0 to first order: a zero eigenvalue, and nothing pulls the
follower's along-track offset d cos(beta) back to zero.

Kinematic dynamics at 20 Hz, perfect sensing, ideal profile.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from theory_support import chain_poses, eq2_rates, jacobian

import fctl
from fctl.controllers import parallel_eq10
from fctl.scenario.spec import ScheduleReference

D0 = 0.8
HALF_PI = math.pi / 2
START = [(0.9, 1.4, 0.1), (0.7, 1.75, -0.1), (0.85, 1.5, 0.05)]
GAINS = {"c=(1,0.5,1,1,1)": (1.0, 0.5, 1.0, 1.0, 1.0), "c=(1,1,2,1,1)": (1.0, 1.0, 2.0, 1.0, 1.0)}


def _terms(c):
    return {
        "parallel10": {
            "d0": D0,
            "beta0": HALF_PI,
            **dict(zip(("c1", "c2", "c3", "c4", "c5"), c, strict=True)),
        }
    }


def _errors(r):
    return np.stack([r.d[:, 1:] - D0, r.beta[:, 1:] - HALF_PI, r.gamma[:, 1:]], axis=-1)


@pytest.mark.parametrize(
    "reference",
    [(0.2, 0.0), ScheduleReference(((0.0, 0.2, 0.1), (10.0, 0.2, 0.0)))],
    ids=["straight", "turn-then-straight"],
)
@pytest.mark.parametrize("gains", list(GAINS))
def test_eq10_converges_for_a_leader_with_square_integrable_turn_rate(
    make_scenario, gains, reference
):
    # Proposition 2 asks v_T >= v0 > 0 and the integral of omega_T^2 finite: a straight leader, or
    # one that turns for 10 s and then drives straight.
    sc = make_scenario(chain_poses(START), _terms(GAINS[gains]), reference=reference, duration=60.0)
    err = _errors(fctl.simulate(sc))
    # Straight: slowest roots -0.17 +- 0.16i / -0.18 +- 0.18i, errors after 60 s below 1e-4
    # (measured <= 8.5e-5). The turn ends at 10 s, 50 s before the end: below 3e-3 (measured 1.5e-3).
    limit = 3e-4 if isinstance(reference, tuple) else 3e-3
    assert np.abs(err[-1]).max() < limit, np.abs(err[-1]).max(axis=1)


@pytest.mark.parametrize("offset", [-0.1, 0.05], ids=["target-ahead", "target-behind"])
def test_without_c2_the_along_track_offset_is_not_corrected(make_scenario, offset):
    # One follower abreast at d0 but with beta = pi/2 + offset: its target is d0 |offset| ahead of
    # or behind it along the track. Straight leader at 0.3 m/s; stable roots -1.84, -0.16 (c2 = 0)
    # and -2.25, -0.19 +- 0.22i (c2 = 0.5).
    start = chain_poses([(D0, HALF_PI + offset, 0.0)])
    along = {}
    for c2 in (0.0, 0.5):
        sc = make_scenario(
            start, _terms((1.0, c2, 1.0, 1.0, 1.0)), reference=(0.3, 0.0), duration=40.0
        )
        r = fctl.simulate(sc)
        along[c2] = r.d[:, 1] * np.cos(r.beta[:, 1])
    # With c2 = 0.5 it is gone after 40 s (measured: below 1e-4 of the start); with c2 = 0 at least
    # 10 % of it is left (measured: 15 % for the target ahead, where the second-order drift on the
    # centre manifold slowly shrinks it; for the target behind the drift makes it grow, x5).
    assert abs(along[0.5][-1]) < 1e-3 * abs(along[0.5][0])
    assert abs(along[0.0][-1]) > 0.1 * abs(along[0.0][0])


def _closed_loop(c, v_t):
    def f(x):
        d, beta, gamma = x
        v, w = parallel_eq10(
            np.array([d]), np.array([beta]), np.array([gamma]), np.array([v_t]), D0, HALF_PI, *c
        )
        return eq2_rates(d, beta, gamma, float(v[0]), float(w[0]), v_t, 0.0)

    return f


@pytest.mark.parametrize("v_t", [0.1, 0.3])
@pytest.mark.parametrize(
    "c",
    [
        (1.0, 0.5, 1.0, 1.0, 1.0),
        (1.0, 1.0, 2.0, 1.0, 1.0),
        (0.3, 2.0, 0.5, 3.0, 0.2),
        (1.0, 0.0, 1.0, 1.0, 1.0),
    ],
    ids=["paper-1", "paper-2", "other", "c2=0"],
)
def test_eq10_jacobian_has_the_characteristic_polynomial_of_paper_notes(c, v_t):
    c1, c2, c3, c4, c5 = c
    x0 = np.array([D0, HALF_PI, 0.0])
    f = _closed_loop(c, v_t)
    np.testing.assert_allclose(f(x0), 0.0, atol=1e-12)
    J = jacobian(f, x0)
    expected_j = np.array([[0.0, 0.0, -v_t], [-c4, -(c3 + c2 / D0), c5], [c4, c3, -c5]])
    np.testing.assert_allclose(J, expected_j, atol=1e-8)
    poly = [1.0, c3 + c5 + c2 / D0, c2 * c5 / D0 + v_t * c4, v_t * c4 * c2 / D0]
    np.testing.assert_allclose(np.poly(J), poly, atol=1e-8)
    eig = np.sort_complex(np.linalg.eigvals(J))
    np.testing.assert_allclose(eig, np.sort_complex(np.roots(poly)), atol=1e-6)
    if c2 > 0:
        assert np.all(eig.real < 0)  # Routh-Hurwitz: stable for every c2 > 0
    else:
        assert np.min(np.abs(eig)) < 1e-8 and np.sum(eig.real < -1e-8) == 2
