"""The car against its closed form: the rear axle's circle of radius wheelbase / tan(delta);
physics within a stated tolerance of it; saturation of the steering angle, the steering rate,
the speed and the turn rate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drive_support import UNLIMITED, circle_fit, command, drive_one, profile

from fctl.registry.drives import get_drive

CAR = get_drive("ackermann")
DT = 0.02


def _car(**limits: float) -> object:
    return profile("car", steer_rate_max=1e9, **{**UNLIMITED, **limits})


def test_a_constant_command_drives_the_circle_of_radius_wheelbase_over_tan_delta() -> None:
    car = _car()
    poses = drive_one(car, "kinematic", 0.3, 0.5)
    delta = math.atan(car.wheelbase * 0.5 / 0.3)  # type: ignore[attr-defined]
    radius = car.wheelbase / math.tan(delta)  # type: ignore[attr-defined]
    np.testing.assert_allclose(np.hypot(poses[:, 0], poses[:, 1] - radius), radius, atol=1e-9)


def test_the_steering_angle_saturates_at_steer_max_and_the_circle_widens() -> None:
    car = _car()
    poses = drive_one(car, "kinematic", 0.3, 3.0)  # asks for delta = 68 deg; the car has 30
    radius = car.wheelbase / math.tan(car.steer_max)  # type: ignore[attr-defined]
    np.testing.assert_allclose(np.hypot(poses[:, 0], poses[:, 1] - radius), radius, atol=1e-9)


def test_the_steering_angle_moves_at_most_steer_rate_max() -> None:
    car = profile("car")
    state: dict[str, object] = {}
    deltas = []
    prev = command(0.3, 0.0)
    for _ in range(10):
        prev = CAR.saturate(command(0.3, 0.5), prev, DT, car, state)
        deltas.append(float(state["delta"][0]))  # type: ignore[index]
    steps = np.diff([0.0, *deltas])
    assert steps[0] == pytest.approx(car.steer_rate_max * DT)  # type: ignore[attr-defined]
    assert (steps <= car.steer_rate_max * DT + 1e-15).all()  # type: ignore[attr-defined]
    assert deltas[-1] == pytest.approx(math.atan(car.wheelbase * 0.5 / 0.3))  # type: ignore[attr-defined]


def test_standing_still_holds_the_steering_angle() -> None:
    car = _car()
    state: dict[str, object] = {"delta": np.array([0.2])}
    out = CAR.saturate(command(0.0, 1.0), command(0.0, 0.0), DT, car, state)
    assert out.v[0] == out.omega[0] == 0.0
    assert state["delta"][0] == 0.2  # type: ignore[index]


def test_speed_saturates_at_v_max_at_omega_max_and_at_accel_max() -> None:
    car = _car(v_max=0.6, omega_max=1.0)
    out = CAR.saturate(command(5.0, 0.0), command(0.0, 0.0), DT, car, {})
    assert out.v[0] == pytest.approx(0.6)
    # Full lock at speed would turn faster than omega_max: the speed gives way, the arc stays.
    out = CAR.saturate(command(0.6, 10.0), command(0.6, 0.0), DT, car, {})
    assert out.omega[0] == pytest.approx(1.0)
    assert out.omega[0] / out.v[0] == pytest.approx(math.tan(car.steer_max) / car.wheelbase)  # type: ignore[attr-defined]
    slow = profile("car")
    out = CAR.saturate(command(0.5, 0.0), command(0.0, 0.0), DT, slow, {})
    assert out.v[0] == pytest.approx(slow.accel_max * DT)


# Physics: rear wheels with an electronic differential and Ackermann-steered front wheels on
# rubber tyres drift a little outward of the kinematic circle (tyre slip under the cornering
# force); the tolerance is 5 % of the radius (measured: about 2.5 %).
PHYSICS_TOLERANCE = 0.05


def test_physics_drives_the_kinematic_circle_within_tolerance() -> None:
    car = profile("car")
    kin = drive_one(car, "kinematic", 0.3, 0.5, duration=15.0)
    phys = drive_one(car, "physics", 0.3, 0.5, duration=15.0)
    *_, r_kin = circle_fit(kin[-200:, :2])
    *_, r_phys = circle_fit(phys[-200:, :2])
    assert r_kin == pytest.approx(0.6, rel=1e-6)
    assert abs(r_phys - r_kin) < PHYSICS_TOLERANCE * r_kin
