"""Where docs/paper-notes.md corrects the paper's approximate statements, measured in fctl.

- The sampled rate of eq. (3): with zero-order hold at the control period dt the error contracts
  by 1 - k dt per tick, a rate of -ln(1 - k dt)/dt, not k.
- Bound (5) with a turning target: the settled error on a circle is 2 d0 |sin(delta/2)| times
  sqrt((1 + c^2) / (1 + 2 c sin(delta) + 4 c^2 sin^2(delta/2))), c = omega_T / k.
- Eq. (10) with c2 = 0: a follower ahead of its slot is thrown off; one behind it closes in only
  like 1/t (1/error grows linearly in t).

Kinematic dynamics, ideal profile, perfect sensing (tests/conftest.py's defaults).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from theory_support import place

import fctl
from fctl.dsl.expectations import Decay
from fctl.expect import evaluate
from fctl.results.measures import position_error

D0 = 0.8


def zoh_rate(k: float, rate: float) -> float:
    return -math.log(1.0 - k / rate) * rate


@pytest.mark.parametrize(
    ("k", "rate", "v_t"),
    [(1.0, 5.0, 0.0), (0.5, 5.0, 0.0), (1.0, 10.0, 0.0), (1.0, 5.0, 0.1)],
    ids=["k1-5Hz", "k0.5-5Hz", "k1-10Hz", "k1-5Hz-moving"],
)
def test_the_sampled_serial_law_decays_at_the_zero_order_hold_rate(
    make_scenario, tmp_path, k, rate, v_t
):
    start = [(0.0, 0.0, 0.0), place((0.0, 0.0, 0.0), 1.1, 0.3, 0.2)]
    sc = make_scenario(
        start,
        {"serial": {"k": k, "d0": D0, "beta0": 0.0}},
        reference=(v_t, 0.0),
        duration=4.0,
        control_rate=rate,
    )
    fctl.simulate(sc, out_dir=tmp_path / "run", keep_arrays=False)
    expected = zoh_rate(k, rate)
    # Over 0.4..2.4 s (about two decades for k = 1 at 5 Hz, above the moving target's O(dt)
    # floor). Measured: 1.1156 (k1-5Hz), 0.52677 (k0.5-5Hz), 1.0536 (k1-10Hz), 1.1196
    # (k1-5Hz-moving) against 1.1157, 0.52680, 1.0536, 1.1157; k is 10.4 %, 5.1 %, 5.1 % and
    # 10.4 % below the formula.
    window = (0.4, 2.4)
    (fit,) = evaluate([Decay("zoh", expected, *window, 0.005)], tmp_path / "run")
    assert fit.passed, fit.detail
    (naive,) = evaluate([Decay("k", k, *window, 0.02)], tmp_path / "run")
    assert naive.passed is False, naive.detail


def bound5_on_a_circle(delta: float, omega_t: float, k: float) -> float:
    c = omega_t / k
    straight = 2.0 * D0 * abs(math.sin(delta / 2.0))
    return straight * math.sqrt(
        (1.0 + c * c) / (1.0 + 2.0 * c * math.sin(delta) + 4.0 * c * c * math.sin(delta / 2.0) ** 2)
    )


@pytest.mark.parametrize(
    ("omega_t", "delta"),
    [(-0.1, math.radians(5)), (-0.05, math.radians(5)), (0.05, math.radians(5)), (-0.05, -0.2)],
)
def test_bound5_with_a_turning_target_settles_on_the_circle_formula(make_scenario, omega_t, delta):
    k = 0.5
    sc = make_scenario(
        [(0.0, 0.0, 0.0), place((0.0, 0.0, 0.0), 0.9, 0.1, 0.05)],
        {"serial": {"k": k, "d0": D0, "beta0": 0.0}},
        reference=(0.1, omega_t),
        duration=80.0,
        neighbour={"bias_beta": delta},
    )
    r = fctl.simulate(sc)
    settled = float(position_error(r.d[-1:, 1], r.beta[-1:, 1], D0, 0.0)[0])
    predicted = bound5_on_a_circle(delta, omega_t, k)
    straight = 2.0 * D0 * abs(math.sin(delta / 2.0))
    # Measured at 80 s: within 1e-5 m of the formula (the slowest transient, at omega_T = -0.1,
    # is 1e-5 m); the formula is 1 % to 4 % away from the straight value in these cases.
    assert settled == pytest.approx(predicted, abs=2e-5)
    assert abs(predicted - straight) > 0.003 * straight
    # Turning against the bias's sense enlarges it, with it shrinks it.
    assert (settled > straight) == (omega_t * delta < 0)


def _eq10_without_c2(make_scenario, along: float, duration: float):
    """One follower abreast of a straight leader (0.2 m/s) at its slot's distance across the
    track, ``along`` metres ahead (> 0) or behind (< 0) of the slot; c = (1, 0, 1, 1, 1)."""
    params = dict(zip(("c1", "c2", "c3", "c4", "c5"), (1.0, 0.0, 1.0, 1.0, 1.0), strict=True))
    sc = make_scenario(
        [(0.0, 0.0, 0.0), (along, -D0, 0.0)],
        {"parallel10": {"d0": D0, "beta0": math.pi / 2, **params}},
        reference=(0.2, 0.0),
        duration=duration,
    )
    r = fctl.simulate(sc)
    return r.t, position_error(r.d[:, 1], r.beta[:, 1], D0, math.pi / 2)


def test_eq10_without_c2_throws_off_a_follower_ahead_of_its_slot(make_scenario):
    t, err = _eq10_without_c2(make_scenario, 0.05, 60.0)
    # Measured: from 0.05 m to 2.29 m at 50 s (the follower swings out and around).
    assert err[0] == pytest.approx(0.05)
    assert err.max() > 10.0 * err[0]


def test_eq10_without_c2_closes_a_gap_behind_the_slot_only_like_1_over_t(make_scenario):
    t, err = _eq10_without_c2(make_scenario, -0.05, 400.0)
    window = t >= 100.0
    inverse = 1.0 / err[window]
    slope, intercept = np.polyfit(t[window], inverse, 1)
    residual = inverse - (slope * t[window] + intercept)
    # 1/error is nearly a straight line in t (an algebraic, not exponential, decay): measured
    # slope 1.034 /(m s), largest departure from the line 1.2 % of its rise over 100..400 s.
    assert 0.8 < slope < 1.3
    assert np.abs(residual).max() < 0.02 * (inverse.max() - inverse.min())
    # So log(error) against log(t) has slope near -1 (measured -0.872 over 100..400 s, tending
    # to -1 as the intercept's share fades), far from any exponential.
    exponent = -np.polyfit(np.log(t[window]), np.log(err[window]), 1)[0]
    assert 0.8 < exponent < 1.05
    assert err[-1] > 1e-3  # still 2.3 mm after 400 s (an exponential at 0.1 /s: 3e-19)
