"""Windowed metrics: analytic oracles, and the same numbers from ``expect`` and results.csv."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fctl.metrics import Window, parameter_unit, rms, settle_time, window_values


def test_settle_time_is_the_first_time_from_which_all_stay_inside() -> None:
    t = np.arange(6, dtype=float)
    err = np.array([[0.5, 0.0], [0.2, 0.0], [0.01, 0.3], [0.02, 0.04], [0.0, 0.01], [0.0, 0.0]])
    assert settle_time(t, err, 0.05) == 3.0
    assert settle_time(t, err, 1.0) == 0.0
    # Out of tolerance at the last sample: never settled.
    assert settle_time(t, np.vstack([err[:-1], [[0.0, 0.2]]]), 0.05) is None


def test_windowed_rms_and_max_over_the_tail() -> None:
    t = np.linspace(0.0, 10.0, 11)
    err = np.column_stack([np.where(t >= 5, 0.1, 1.0), np.where(t >= 5, 0.2, 2.0)])
    v = window_values(t, err, 10.0, Window())  # default: the second half, t >= 5
    assert v["error_rms_window"] == pytest.approx(math.sqrt((0.1**2 + 0.2**2) / 2))
    assert v["error_max_window"] == pytest.approx(0.2)
    assert v["window_after"] == 5.0
    v = window_values(t, err, 10.0, Window(after=0.0, tolerance=0.25))
    assert v["error_max_window"] == pytest.approx(2.0)
    assert v["settle_time"] == 5.0


def test_rms_ignores_missing_samples() -> None:
    assert rms(np.array([3.0, np.nan, 4.0])) == pytest.approx(math.sqrt(12.5))
    assert math.isnan(rms(np.array([np.nan])))


@pytest.mark.parametrize(
    ("name", "unit"),
    [("d0", "m"), ("serial.beta0", "rad"), ("k", "-"), ("noise_beta", "rad"), ("nonsense", "")],
)
def test_parameter_units(name: str, unit: str) -> None:
    assert parameter_unit(name) == unit
