"""The control laws against the paper's closed-form properties, without any simulator."""

import numpy as np
import pytest

from fctl.controllers import avoid, blend_weights, parallel, parallel_eq10, saturate, serial
from fctl.geometry import relative_state, wrap


def _body_target_rate(d, beta, gamma, v, omega, v_t):
    """d/dt of the target's position in the follower frame, by differentiating the geometry."""
    px, py = d * np.cos(beta), d * np.sin(beta)
    return v_t * np.cos(gamma) - v + omega * py, -v_t * np.sin(gamma) - omega * px


@pytest.mark.parametrize("beta0", [0.0, 0.4, -0.6, 1.2], ids=lambda b: f"beta0={b}")
def test_serial_law_makes_both_body_frame_errors_decay_at_rate_k(beta0):
    rng = np.random.default_rng(1)
    d = rng.uniform(0.3, 2.0, 50)
    beta = rng.uniform(-1.4, 1.4, 50)
    gamma = rng.uniform(-np.pi, np.pi, 50)
    v_t = rng.uniform(-0.2, 0.3, 50)
    k, d0 = 0.7, 0.8
    v, w = serial(d, beta, gamma, v_t, d0, beta0, k)
    dx, dy = _body_target_rate(d, beta, gamma, v, w, v_t)
    np.testing.assert_allclose(dx, -k * (d * np.cos(beta) - d0 * np.cos(beta0)), atol=1e-12)
    np.testing.assert_allclose(dy, -k * (d * np.sin(beta) - d0 * np.sin(beta0)), atol=1e-12)


def test_serial_law_stays_finite_on_its_singular_set():
    d = np.array([0.0, 1.0, 1.0, 0.0])
    beta = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi / 2])
    v, w = serial(d, beta, np.zeros(4), np.full(4, 0.1), 0.8, 0.0, 1.0)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(w))


def test_parallel_law_holds_the_rigid_turn_equilibrium():
    # A follower exactly at (d0, pi/2, 0) of a leader turning at omega_T keeps its place when it
    # drives the outer arc: v = v_T + omega_T d0, omega = omega_T.
    v, w = parallel(np.array([0.8]), np.array([np.pi / 2]), np.array([0.0]), np.array([0.1]), np.array([0.05]), 0.8, np.pi / 2, 1.0, 1.0)
    assert v[0] == pytest.approx(0.1 + 0.05 * 0.8)
    assert w[0] == pytest.approx(0.05)


def test_parallel_mirror_side_is_the_reflection():
    args = (np.array([0.9]), np.array([1.4]), np.array([0.1]), np.array([0.1]), np.array([0.03]))
    v, w = parallel(*args, 0.8, np.pi / 2, 1.0, 1.0)
    d, b, g, vt, wt = args
    vm, wm = parallel(d, -b, -g, vt, -wt, 0.8, -np.pi / 2, 1.0, 1.0)
    assert vm[0] == pytest.approx(v[0]) and wm[0] == pytest.approx(-w[0])


def test_eq10_is_at_rest_in_its_equilibrium():
    v, w = parallel_eq10(np.array([0.8]), np.array([np.pi / 2]), np.array([0.0]), np.array([0.1]), 0.8, np.pi / 2, 1, 0.5, 1, 1, 1)
    assert v[0] == pytest.approx(0.1) and w[0] == pytest.approx(0.0)


def test_avoid_has_propositions_3_equilibria_and_stability():
    k1, k2 = 0.1, 0.5
    alpha = np.linspace(0, 2 * np.pi, 721, endpoint=False)
    _, w = avoid(alpha, k1, k2)
    zeros = alpha[np.flatnonzero(np.diff(np.sign(w)) != 0)]
    # phi' = omega(alpha) with alpha = phi - theta0: equilibria where omega changes sign.
    assert len(zeros) == 2
    np.testing.assert_allclose(sorted(zeros), [np.pi / 2, 3 * np.pi / 2], atol=np.deg2rad(0.6))
    slope = np.gradient(w, alpha)
    assert slope[np.argmin(abs(alpha - np.pi / 2))] > 0  # unstable: facing the contour
    assert slope[np.argmin(abs(alpha - 3 * np.pi / 2))] < 0  # stable: facing away


def test_avoid_speed_backs_off_head_on_and_is_continuous():
    alpha = np.linspace(0, 2 * np.pi, 2001)
    v, _ = avoid(alpha, 0.2, 1.0)
    assert avoid(np.array([np.pi / 2]), 0.2, 1.0)[0][0] == pytest.approx(-0.2)
    assert avoid(np.array([3 * np.pi / 2]), 0.2, 1.0)[0][0] == pytest.approx(0.2)
    assert np.max(np.abs(np.diff(v))) < 0.01


@pytest.mark.parametrize(
    "terms,expect",
    [
        ((True, True, True), (0.3 * 0.6, 0.3 * 0.4, 0.7)),
        ((False, True, True), (0.0, 0.3, 0.7)),
        ((True, True, False), (0.6, 0.4, 0.0)),
        ((False, False, True), (0.0, 0.0, 1.0)),
        ((True, False, False), (1.0, 0.0, 0.0)),
    ],
    ids=["eq12", "serial+parallel", "f_S", "parallel-only", "avoid-only"],
)
def test_blend_weights_follow_eq12(terms, expect):
    has = [np.array([x]) for x in terms]
    w = blend_weights(np.array([0.6]), np.array([0.3]), *has, np.array([True]))
    np.testing.assert_allclose([w.avoid[0], w.serial[0], w.parallel[0]], expect)


def test_saturation_keeps_curvature_and_bounds():
    v, w = saturate(np.array([2.0]), np.array([4.0]), np.zeros(1), np.zeros(1), 10.0, 0.5, 2.0, 1e9, 0.03, 0.16, 1e9, 1e9)
    assert v[0] == pytest.approx(0.5) and w[0] == pytest.approx(1.0)
    v, w = saturate(np.array([np.nan]), np.array([np.inf]), np.zeros(1), np.zeros(1), 0.05, 0.5, 2.0, 30, 0.03, 0.16, 1.0, 2.0)
    assert v[0] == 0.0 and w[0] == 0.0


def test_saturation_of_a_robot_is_the_same_beside_a_non_finite_or_huge_command():
    # Saturation tames NaN, inf and huge commands apart from the rest; every other robot's
    # command comes out bit for bit as it does in a team without them, the huge one at the limit.
    rng = np.random.default_rng(3)
    v, w = rng.normal(0.0, 1.0, 6), rng.normal(0.0, 3.0, 6)
    v_prev, w_prev = rng.normal(0.0, 0.3, 6), rng.normal(0.0, 1.0, 6)
    limits = (0.05, 0.5, 2.0, 30.0, 0.03, 0.16, 1.0, 2.0)
    plain_v, plain_w = saturate(v, w, v_prev, w_prev, *limits)
    for bad in (np.nan, np.inf, -np.inf, 1e300):
        hostile_v = v.copy()
        hostile_v[2] = bad
        out_v, out_w = saturate(hostile_v, w, v_prev, w_prev, *limits)
        others = np.arange(6) != 2
        assert out_v[others].tobytes() == plain_v[others].tobytes()
        assert out_w[others].tobytes() == plain_w[others].tobytes()
        assert np.isfinite(out_v[2]) and abs(out_v[2] - v_prev[2]) <= 1.0 * 0.05 + 1e-12

def test_relative_state_conventions():
    poses = np.array([[1.0, 1.0, 0.3], [0.0, 0.0, np.pi / 4]])
    d, b, g = relative_state(poses, np.array([-1, 0]))
    assert d[1] == pytest.approx(np.sqrt(2))
    assert b[1] == pytest.approx(0.0)  # the target lies straight ahead
    assert g[1] == pytest.approx(wrap(np.pi / 4 - 0.3))
