"""Theorems 1-3 (parallel tracking, eq. (7)-(8)) reproduced in simulation, chain of 4.

Linearised about (d0, pi/2, 0) behind a target at constant (v_T, omega_T), the closed loop is
(docs/paper-notes.md; checked numerically below)

    Delta d' = omega_T d0 Delta beta - v_T gamma,  Delta beta' = -(k1 + omega_T/d0) Delta d - k2 Delta beta,
    gamma' = -gamma,

so the (Delta d, Delta beta) block has trace -k2 and determinant omega_T (k1 d0 + omega_T): stable
for omega_T > 0 (Theorems 1-2) and for omega_T < -k1 d0, a saddle for -k1 d0 < omega_T < 0, a
zero eigenvalue at omega_T = 0 (Theorem 3). beta0 = -pi/2 is the mirror image (omega_T -> -omega_T).

Kinematic dynamics at 20 Hz, perfect sensing, ideal profile. Every follower of the chain has the
same (Delta d, Delta beta) block: its target turns at omega_T too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from theory_support import chain_poses, eq2_rates, fit_decay_rate, jacobian

import fctl
from fctl.controllers import parallel

D0 = 0.8
K1 = 1.0
K2 = 1.0
HALF_PI = math.pi / 2
# Followers 2..4 start off the equilibrium by up to 0.1 m in d, 0.18 rad in beta, 0.1 rad in
# gamma (right side; the left side negates beta and gamma).
START = [(0.9, 1.4, 0.1), (0.7, 1.75, -0.1), (0.85, 1.5, 0.05)]


def _start(beta0: float, rel=START):
    side = 1.0 if beta0 > 0 else -1.0
    return chain_poses([(d, side * b, side * g) for d, b, g in rel])


def _run(make_scenario, beta0, reference, rel=START, duration=60.0):
    sc = make_scenario(
        _start(beta0, rel),
        {"parallel": {"d0": D0, "beta0": beta0, "k1": K1, "k2": K2}},
        reference=reference,
        duration=duration,
        control_rate=20.0,
    )
    r = fctl.simulate(sc)
    errors = np.stack(
        [r.d[:, 1:] - D0, r.beta[:, 1:] - beta0, r.gamma[:, 1:]], axis=-1
    )  # (T, 3, 3)
    return r, errors


def _block_eigenvalues(omega_t: float) -> np.ndarray:
    det = omega_t * (K1 * D0 + omega_t)
    return np.roots([1.0, K2, det])


@pytest.mark.parametrize(
    ("beta0", "reference"),
    [
        (HALF_PI, (0.2, 0.1)),
        (HALF_PI, (0.3, 0.2)),
        (HALF_PI, (1.0, -1.0)),
        (-HALF_PI, (0.2, -0.1)),
        (-HALF_PI, (1.0, 1.0)),
    ],
    ids=[
        "right-ccw-slow",
        "right-ccw-fast",
        "right-cw-beyond-k1d0",
        "left-mirror-cw",
        "left-mirror-ccw-beyond-k1d0",
    ],
)
def test_parallel_converges_where_the_linearisation_is_stable(make_scenario, beta0, reference):
    r, err = _run(make_scenario, beta0, reference)
    side_omega = reference[1] * (1.0 if beta0 > 0 else -1.0)
    slow = float(np.min(-np.real(_block_eigenvalues(side_omega))))
    # After 60 s all three errors of every follower are below 1 mm / 1 mrad (measured: 2.9e-4 for
    # the slowest case, slow eigenvalue -0.1; the others below 1e-7).
    assert np.abs(err[-1]).max() < 1e-3, np.abs(err[-1]).max(axis=1)
    # Follower 2's error dies at the slow eigenvalue's rate, within 10 %, fitted where the fast
    # modes (rates >= 0.72) are gone and above the 1e-7 floor of the integration (measured 0.101
    # against 0.1, 0.2764 against 0.2764, 0.262 against 0.276 beyond -k1 d0).
    e2 = np.abs(err[:, 0, :]).max(axis=1)
    late = (r.t >= 10.0) & (e2 > 1e-7)
    rate = fit_decay_rate(r.t[late], e2[late], decades=12.0)
    assert rate == pytest.approx(slow, rel=0.10)
    assert r.summary["collisions"] == 0


@pytest.mark.parametrize("beta0", [HALF_PI, -HALF_PI], ids=["right", "left"])
def test_straight_leader_leaves_a_bounded_error_that_does_not_converge(make_scenario, beta0):
    # Theorem 3. The equilibria for omega_T = 0 form a family: gamma = 0, the follower driving at
    # v_T, i.e. k1 Delta d + k2 Delta beta = 0 (side-signed beta); any Delta d is one of them.
    r, err = _run(make_scenario, beta0, (0.1, 0.0))
    side = 1.0 if beta0 > 0 else -1.0
    dd, db, g = err[-1, :, 0], side * err[-1, :, 1], err[-1, :, 2]
    np.testing.assert_allclose(K1 * dd + K2 * db, 0.0, atol=1e-6)  # measured 1e-14
    np.testing.assert_allclose(g, 0.0, atol=1e-6)
    # ... but not the formation's: followers 2 and 3 keep about 0.1 m of distance error
    # (measured 0.093 and 0.099: Delta d(0) - v_T gamma(0) to first order).
    assert np.all(np.abs(dd[:2]) > 0.05)
    # Bounded: never more than the initial error (measured: 0.101 m, 0.179 rad against 0.1, 0.179).
    initial = np.abs(err[0]).max(axis=0)
    assert np.all(np.abs(err).max(axis=(0, 1)) <= 1.05 * initial)


@pytest.mark.parametrize(
    ("beta0", "reference"),
    [(HALF_PI, (0.3, -0.2)), (HALF_PI, (0.1, -0.05)), (-HALF_PI, (0.3, 0.2))],
    ids=["right-cw-0.2", "right-cw-0.05", "left-mirror-ccw-0.2"],
)
def test_parallel_diverges_for_omega_between_minus_k1d0_and_zero(make_scenario, beta0, reference):
    # Only follower 2 is disturbed, by 1 cm and 0.01 rad; the saddle's unstable eigenvalue
    # (0.108 /s for omega_T = -0.2, 0.036 /s for -0.05) carries it away.
    rel = [(D0 + 0.01, HALF_PI + 0.01, 0.0), (D0, HALF_PI, 0.0), (D0, HALF_PI, 0.0)]
    r, err = _run(make_scenario, beta0, reference, rel=rel)
    side_omega = reference[1] * (1.0 if beta0 > 0 else -1.0)
    growth = float(np.max(np.real(_block_eigenvalues(side_omega))))
    assert growth > 0.0
    dd = np.abs(err[:, 0, 0])
    assert dd.max() > 5 * dd[0]
    # While linear (|Delta d| < 0.1 m) and once the stable modes have died (t >= 5 s), |Delta d|
    # grows at the unstable eigenvalue, within 10 % (measured 0.114 and 0.0386 against 0.108 and
    # 0.0362: within 7 %).
    linear = (r.t >= 5.0) & (np.maximum.accumulate(dd) < 0.1)
    slope = np.polyfit(r.t[linear], np.log(dd[linear]), 1)[0]
    assert slope == pytest.approx(growth, rel=0.10)


@pytest.mark.parametrize("omega_t", [0.1, 0.2, 0.0, -0.05, -0.2, -1.0])
def test_linearisation_in_paper_notes(omega_t):
    # The Jacobian of eq. (2) closed by fctl's eq. (7)-(8) at (d0, pi/2, 0), by central
    # differences, against the matrix written in docs/paper-notes.md.
    v_t = 0.3

    def closed_loop(x):
        d, beta, gamma = x
        v, w = parallel(
            np.array([d]),
            np.array([beta]),
            np.array([gamma]),
            np.array([v_t]),
            np.array([omega_t]),
            D0,
            HALF_PI,
            K1,
            K2,
        )
        return eq2_rates(d, beta, gamma, float(v[0]), float(w[0]), v_t, omega_t)

    x0 = np.array([D0, HALF_PI, 0.0])
    np.testing.assert_allclose(closed_loop(x0), 0.0, atol=1e-12)  # an equilibrium
    expected = np.array(
        [[0.0, omega_t * D0, -v_t], [-(K1 + omega_t / D0), -K2, 0.0], [0.0, 0.0, -1.0]]
    )
    np.testing.assert_allclose(jacobian(closed_loop, x0), expected, atol=1e-8)
