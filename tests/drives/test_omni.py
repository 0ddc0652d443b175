"""The omni drive against its closed forms: straight lines in any direction, circles; physics
within a stated tolerance of the kinematic step; saturation at each limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drive_support import UNLIMITED, circle_fit, command, drive_one, profile

from fctl.registry.drives import get_drive

OMNI = get_drive("omni")
DT = 0.02


def _drive(twist: tuple[float, float, float], start: tuple[float, float, float], ticks: int) -> np.ndarray:
    poses = [np.array([start], dtype=float)]
    cmd = command(twist[0], twist[2], twist[1])
    for _ in range(ticks):
        poses.append(OMNI.step(poses[-1], cmd, DT, None))
    return np.concatenate(poses)


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5], ids=["east", "north-east", "south-west"])
@pytest.mark.parametrize("vx, vy", [(0.3, 0.0), (0.0, 0.2), (-0.1, 0.25)], ids=["ahead", "left", "back-left"])
def test_a_constant_velocity_drives_a_straight_line_at_constant_heading(heading: float, vx: float, vy: float) -> None:
    path = _drive((vx, vy, 0.0), (1.0, -2.0, heading), 500)
    t = DT * np.arange(len(path))
    c, s = math.cos(heading), math.sin(heading)
    np.testing.assert_allclose(path[:, 0], 1.0 + t * (vx * c - vy * s), atol=1e-12)
    np.testing.assert_allclose(path[:, 1], -2.0 + t * (vx * s + vy * c), atol=1e-12)
    np.testing.assert_allclose(path[:, 2], heading, atol=0)


@pytest.mark.parametrize("twist", [(0.3, 0.0, 0.5), (0.0, 0.2, -0.4), (0.2, -0.1, 1.5)], ids=["forward", "sideways", "oblique"])
def test_a_constant_twist_drives_its_circle(twist: tuple[float, float, float]) -> None:
    vx, vy, w = twist
    path = _drive(twist, (0.5, 0.5, 0.3), 800)
    # The centre of turn sits at (-vy, vx) / w in the start frame; the radius is |(vx, vy)| / |w|.
    c, s = math.cos(0.3), math.sin(0.3)
    cx, cy = 0.5 + (-vy * c - vx * s) / w, 0.5 + (-vy * s + vx * c) / w
    radius = math.hypot(vx, vy) / abs(w)
    np.testing.assert_allclose(np.hypot(path[:, 0] - cx, path[:, 1] - cy), radius, atol=1e-12)
    t = DT * np.arange(len(path))
    heading_error = np.angle(np.exp(1j * (path[:, 2] - (0.3 + w * t))))
    np.testing.assert_allclose(heading_error, 0.0, atol=1e-9)


def test_a_run_of_the_omni_robot_drives_the_closed_form_circle() -> None:
    poses = drive_one(profile("omni", **UNLIMITED), "kinematic", 0.3, 0.5)
    np.testing.assert_allclose(np.hypot(poses[:, 0], poses[:, 1] - 0.6), 0.6, atol=1e-9)


# Physics: the chassis' velocity is reset to the twist before every physics step, so it follows
# the kinematic circle closely; the tolerance is 1 % of the radius (measured: 0.25 %).
PHYSICS_TOLERANCE = 0.01


def test_physics_follows_the_kinematic_circle_within_tolerance() -> None:
    robot = profile("omni")
    kin = drive_one(robot, "kinematic", 0.3, 0.5)
    phys = drive_one(robot, "physics", 0.3, 0.5)
    *_, r_kin = circle_fit(kin[-100:, :2])
    *_, r_phys = circle_fit(phys[-100:, :2])
    assert abs(r_phys - r_kin) < PHYSICS_TOLERANCE * r_kin
    assert np.hypot(*(phys[-1, :2] - kin[-1, :2])) < 2 * PHYSICS_TOLERANCE * r_kin


def test_speed_saturates_at_v_max_in_the_commanded_direction_keeping_the_curvature() -> None:
    p = profile("omni", accel_max=1e9, alpha_max=1e9)
    out = OMNI.saturate(command(0.6, 1.0, 0.8), command(0, 0, 0), DT, p, {})
    assert math.hypot(out.v[0], out.vy[0]) == pytest.approx(p.v_max)
    assert out.vy[0] / out.v[0] == pytest.approx(0.8 / 0.6)
    assert out.omega[0] / math.hypot(out.v[0], out.vy[0]) == pytest.approx(1.0 / 1.0)


def test_turn_rate_saturates_at_omega_max() -> None:
    p = profile("omni", accel_max=1e9, alpha_max=1e9)
    out = OMNI.saturate(command(0.1, 10.0), command(0, 0), DT, p, {})
    assert abs(out.omega[0]) == pytest.approx(p.omega_max)
    assert out.v[0] == pytest.approx(0.1 * p.omega_max / 10.0)


def test_acceleration_saturates_as_one_vector() -> None:
    p = profile("omni")
    out = OMNI.saturate(command(0.3, 0.0, 0.4), command(0, 0, 0), DT, p, {})
    assert math.hypot(out.v[0], out.vy[0]) == pytest.approx(p.accel_max * DT)
    assert out.vy[0] / out.v[0] == pytest.approx(0.4 / 0.3)
    spin = OMNI.saturate(command(0.0, 3.0), command(0, 0), DT, p, {})
    assert spin.omega[0] == pytest.approx(p.alpha_max * DT)


def test_non_finite_commands_become_zero_and_huge_ones_saturate() -> None:
    p = profile("omni", accel_max=1e9, alpha_max=1e9)
    out = OMNI.saturate(command([math.nan, 1e308], [math.inf, 0.0], [0.0, 1e308], n=2), command(0, 0, 0, n=2), DT, p, {})
    assert out.v[0] == out.omega[0] == out.vy[0] == 0.0
    assert math.hypot(out.v[1], out.vy[1]) == pytest.approx(p.v_max)


# The chassis is kept level (fctl.drives.omni: set level before each step, its roll and pitch
# inertia raised): on a straight line each tick's step is the kinematic one. Measured: an offset
# of 1.8e-9 m in the first tick (the box settling on the ground), then steps equal to 1e-15 m;
# before, the box rocked on its contacts and its base frame strayed 5e-5 m from the line.
# (Turning, physics turns the velocity substep by substep where the kinematic step is the exact
# arc: the circle test above.)
LEVEL_TOLERANCE = 1e-8


@pytest.mark.parametrize("v", [0.3, -0.15], ids=["ahead", "back"])
def test_physics_drives_the_kinematic_straight_line(v: float) -> None:
    robot = profile("omni", **UNLIMITED)
    kin = drive_one(robot, "kinematic", v, 0.0)
    phys = drive_one(robot, "physics", v, 0.0)
    np.testing.assert_allclose(phys[:, :2], kin[:, :2], rtol=0, atol=LEVEL_TOLERANCE)
