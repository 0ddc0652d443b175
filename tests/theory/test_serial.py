"""Proposition 1 (serial tracking, eq. (3)) reproduced in simulation, chain of 4.

Continuous time: both body-frame errors e = p - p0 (p the target's position in the follower's
frame, p0 = d0 (cos beta0, sin beta0)) obey e' = -k e, so Delta d = d cos beta - d0 cos beta0
follows Delta d(0) exp(-kt), and p travels a straight segment towards p0, so |beta - beta0| never
grows (docs/paper-notes.md).

fctl runs the law at the control rate with zero-order hold, and a follower knows its target's
command of the previous tick (one control period of communication latency; the first tick sees
v = 0, nothing having been sent yet). Both depart from the continuous result by O(dt):

- latency: with the target's speed known one tick late, e' = -k e + (v_j - v_hat_j)(cos gamma,
  -sin gamma), the law being an exact linearisation in v_hat_j. Summed over ticks, Delta d moves
  at most dt * TV(v_j) off the exponential, TV the total variation of the target's command
  (starting from 0), and beta moves at most dt |v_j(t_k) - v_j(t_k-1)| / d per tick.
- zero-order hold: measured at most 0.27 k dt |e(0)| (at 20 and at 50 Hz alike: first order in
  dt) in all cases here, without latency; tolerance k dt |e(0)|.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from theory_support import chain_poses, fit_decay_rate

import fctl
from fctl.controllers import serial
from fctl.geometry import relative_state
from fctl.sim.dynamics import integrate_unicycle

K = 0.5
D0 = 0.8
# 50 Hz: k dt = 0.01, which keeps the O(dt) departures below 1 % of the initial errors for the
# direct follower of the leader; 20 Hz is used where the dt-scaling itself is measured.
RATE = 50.0
DURATION = 30.0

# name: (beta0, (d, beta, gamma) of followers 2..4 relative to their targets at t = 0, (v_T, omega_T)).
# Every follower starts with |beta(0)| < pi/2 and |beta(0) - beta0| < pi/2 (the proposition's domain).
CASES = {
    "behind-turning": (0.0, [(1.5, 0.6, 0.3), (0.5, -0.8, -0.4), (1.2, 1.0, 0.5)], (0.1, -0.03)),
    "sloped-straight": (0.5, [(1.0, -0.5, 0.2), (1.5, 1.2, -0.3), (0.6, 0.0, 0.0)], (0.1, 0.0)),
    "negative-slope-turning": (
        -0.6,
        [(0.6, -1.3, -0.5), (2.0, 0.2, 0.8), (1.0, -0.1, -0.2)],
        (0.15, 0.05),
    ),
    "near-quarter-turn-error": (
        0.3,
        [(1.0, -1.2, 0.0), (0.8, 1.4, 0.3), (1.1, 0.9, -0.6)],
        (0.1, 0.0),
    ),
}
TARGETS = np.array([-1, 0, 1, 2])


def _serial(beta0: float) -> dict[str, dict[str, float]]:
    return {"serial": {"k": K, "d0": D0, "beta0": beta0}}


@pytest.fixture(scope="module")
def kinematic_runs(make_scenario):
    cache: dict[tuple[str, float], fctl.sim.loop.Results] = {}

    def get(case: str, rate: float = RATE):
        if (case, rate) not in cache:
            beta0, rel, ref = CASES[case]
            sc = make_scenario(
                chain_poses(rel),
                _serial(beta0),
                reference=ref,
                duration=DURATION,
                control_rate=rate,
            )
            cache[case, rate] = fctl.simulate(sc)
        return cache[case, rate]

    return get


def zoh_reference(case: str, rate: float, latency: bool) -> np.ndarray:
    """Poses (T, 4, 3) of eq. (3) under zero-order hold, written without fctl's loop: with
    ``latency`` each follower uses its target's previous command (0 on the first tick), without
    it the command of the same tick (computed down the chain)."""
    beta0, rel, (v_t, w_t) = CASES[case]
    dt = 1.0 / rate
    poses = np.array(chain_poses(rel))
    v_prev = np.zeros(4)
    out = []
    for _ in range(int(round(DURATION / dt)) + 1):
        out.append(poses.copy())
        d, b, g = relative_state(poses, TARGETS)
        v, w = np.zeros(4), np.zeros(4)
        v[0], w[0] = v_t, w_t
        for i in range(1, 4):
            v_target = v_prev[i - 1] if latency else v[i - 1]
            vi, wi = serial(
                d[i : i + 1], b[i : i + 1], g[i : i + 1], np.array([v_target]), D0, beta0, K
            )
            v[i], w[i] = vi[0], wi[0]
        v_prev = v
        poses = integrate_unicycle(poses, v, w, dt)
    return np.array(out)


def delta_d(poses: np.ndarray, beta0: float) -> np.ndarray:
    rel = [relative_state(p, TARGETS) for p in poses]
    return np.array([d * np.cos(b) for d, b, _ in rel])[:, 1:] - D0 * math.cos(beta0)


def test_kinematic_loop_is_eq3_under_zero_order_hold_with_one_tick_latency(kinematic_runs):
    # The tolerances below are derived for exactly this discrete system; fctl's loop with perfect
    # sensing and the ideal profile reproduces it bit for bit (same controller and integrator).
    case = "sloped-straight"
    r = kinematic_runs(case)
    ref = zoh_reference(case, RATE, latency=True)
    np.testing.assert_allclose(r.poses, ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("case", list(CASES))
def test_delta_d_follows_exp_minus_kt(kinematic_runs, case):
    beta0, _, _ = CASES[case]
    r = kinematic_runs(case)
    dt = 1.0 / RATE
    dd = r.d[:, 1:] * np.cos(r.beta[:, 1:]) - D0 * math.cos(beta0)
    predicted = dd[0] * np.exp(-K * r.t)[:, None]
    e0 = np.hypot(dd[0], r.d[0, 1:] * np.sin(r.beta[0, 1:]) - D0 * math.sin(beta0))
    v_target = r.v[:, :-1]  # column i: the command of follower i+2's target
    tv = np.abs(np.diff(np.vstack([np.zeros((1, 3)), v_target]), axis=0)).sum(axis=0)
    tolerance = K * dt * e0 + dt * tv
    deviation = np.abs(dd - predicted).max(axis=0)
    assert np.all(deviation <= tolerance), f"deviation {deviation} > tolerance {tolerance}"
    # Fitted over two decades of decay: within 3 % of k at 50 Hz (measured: at most 2.3 %).
    for i in range(3):
        assert fit_decay_rate(r.t, dd[:, i]) == pytest.approx(K, rel=0.03), f"robot {i + 2}"
    # The direct follower of a constant-command leader sees latency only on the first tick.
    assert deviation[0] <= 0.01 * e0[0] + dt * CASES[case][2][0]


@pytest.mark.parametrize("case", list(CASES))
def test_beta_error_never_grows(kinematic_runs, case):
    beta0, _, _ = CASES[case]
    r = kinematic_runs(case)
    dt = 1.0 / RATE
    growth = np.diff(np.abs(r.beta[:, 1:] - beta0), axis=0)
    # Per tick, the latency can turn the bearing by up to dt |change of the target's command| / d;
    # the zero-order hold adds O(dt^2) (measured <= 2.5e-7 rad at 50 Hz, tolerance 1e-6).
    v_target = r.v[:, :-1]
    jump = np.abs(np.diff(np.vstack([np.zeros((1, 3)), v_target]), axis=0))
    allowed = dt * jump[:-1] / r.d[:-1, 1:] + 1e-6
    assert np.all(growth <= allowed), f"largest excess {np.max(growth - allowed)} rad"
    # And the bearing error does reach zero.
    assert np.all(np.abs(r.beta[-1, 1:] - beta0) < 1e-4)


def test_communication_latency_effect_is_first_order_in_dt(kinematic_runs):
    # The case with the largest latency effect (follower 3 starts at beta = 1.2: large commands).
    case = "sloped-straight"
    beta0 = CASES[case][0]
    effect = {}
    for rate in (20.0, RATE):
        r = kinematic_runs(case, rate)
        without = delta_d(zoh_reference(case, rate, latency=False), beta0)
        effect[rate] = np.abs(
            r.d[:, 1:] * np.cos(r.beta[:, 1:]) - D0 * math.cos(beta0) - without
        ).max(axis=0)
    # Measured: followers (2, 3, 4) 4.9, 19.8, 80.5 mm at 20 Hz; 2.0, 8.1, 36.0 mm at 50 Hz.
    # Follower 2's effect is only the first tick (v_T dt); halving dt about halves every effect.
    assert effect[20.0][0] == pytest.approx(0.1 / 20.0, rel=0.05)
    ratio = effect[20.0] / effect[RATE]
    assert np.all((ratio > 2.0) & (ratio < 2.8)), ratio  # dt ratio 2.5
    # Without latency the bearing error is monotone up to the O(dt^2) of the hold.
    no_latency = zoh_reference(case, RATE, latency=False)
    beta = np.array([relative_state(p, TARGETS)[1] for p in no_latency])[:, 1:]
    assert np.diff(np.abs(beta - beta0), axis=0).max() < 1e-6


# Follower i of a leader turning at omega_T rides a circle of radius R_i = sqrt(R_{i-1}^2 - d0^2)
# about the leader's centre (R_1 = v_T / |omega_T|), its target d0 straight ahead: then
# sin(gamma_i) = -omega_T d0 / v_{i-1} = sign(-omega_T) d0 / R_{i-1}. gamma -> 0 only if omega_T = 0.
def _gamma_turning(v_t: float, omega_t: float) -> np.ndarray:
    radius = v_t / abs(omega_t)
    out = []
    for _ in range(3):
        out.append(math.copysign(math.asin(D0 / radius), -omega_t))
        radius = math.sqrt(radius**2 - D0**2)
    return np.array(out)


@pytest.mark.parametrize(
    ("v_t", "omega_t"),
    [(0.1, 0.0), (0.1, -0.03), (0.15, 0.05)],
    ids=["straight", "turning-cw", "turning-ccw"],
)
def test_gamma_tends_to_zero_only_for_a_straight_leader(make_scenario, v_t, omega_t):
    rel = [(1.0, 0.2, 0.1), (0.9, -0.2, -0.1), (0.7, 0.1, 0.1)]
    sc = make_scenario(
        chain_poses(rel), _serial(0.0), reference=(v_t, omega_t), duration=90.0, control_rate=20.0
    )
    r = fctl.simulate(sc)
    expected = np.zeros(3) if omega_t == 0.0 else _gamma_turning(v_t, omega_t)
    # gamma relaxes at about v/d0 (0.12 /s), slower down the chain: after 90 s within 1 mrad
    # (measured: at most 0.24 mrad, follower 4 of the straight leader).
    np.testing.assert_allclose(r.gamma[-1, 1:], expected, atol=1e-3)
    if omega_t != 0.0:
        assert np.all(np.abs(expected) > 0.2)


# Physics: the wheeled URDF driven by velocity motors at 120 Hz, 6 substeps per 20 Hz tick.
# Milder starts than above: the ideal profile's unbounded commands make the wheels slip.
@pytest.mark.parametrize("profile", ["ideal", "diffdrive"])
@pytest.mark.parametrize("case", ["behind-turning", "negative-slope-turning"])
def test_physics_decay_rate_within_ten_percent_of_k(make_scenario, case, profile):
    beta0, rel, ref = CASES[case]
    sc = make_scenario(
        chain_poses(rel),
        _serial(beta0),
        reference=ref,
        duration=20.0,
        control_rate=20.0,
        dynamics="physics",
        profile=profile,
    )
    r = fctl.simulate(sc)
    dd = r.d[:, 1:] * np.cos(r.beta[:, 1:]) - D0 * math.cos(beta0)
    rates = [fit_decay_rate(r.t, dd[:, i]) for i in range(3)]
    # Measured: all within 3 % of k (wheel dynamics and slip are small at these speeds).
    np.testing.assert_allclose(rates, K, rtol=0.10)
    assert r.summary["collisions"] == 0
