"""The differential drive as a registered drive: today's saturation and unicycle step, and the
off-axis point that realises a velocity command."""

from __future__ import annotations

import numpy as np
from drive_support import command, profile

from fctl.controllers.saturate import saturate
from fctl.registry.drives import get_drive
from fctl.sim.dynamics import integrate_unicycle

DIFF = get_drive("diffdrive")
DT = 0.05


def test_its_saturation_and_step_are_the_unicycle_functions_bit_for_bit() -> None:
    p = profile("diffdrive")
    rng = np.random.default_rng(3)
    v, w = rng.normal(0, 1, 50), rng.normal(0, 5, 50)
    prev = command(rng.normal(0, 0.2, 50), rng.normal(0, 1, 50), n=50)
    out = DIFF.saturate(command(v, w, n=50), prev, DT, p, {})
    want = saturate(v, w, prev.v, prev.omega, DT, p.v_max, p.omega_max, p.wheel_speed_max, p.wheel_radius, p.track_width, p.accel_max, p.alpha_max)
    assert np.array_equal(out.v, want[0]) and np.array_equal(out.omega, want[1])
    poses = rng.normal(0, 1, (50, 3))
    assert np.array_equal(DIFF.step(poses, out, DT, p), integrate_unicycle(poses, out.v, out.omega, DT))


def test_a_velocity_command_drives_the_off_axis_point_at_that_velocity() -> None:
    p = profile("diffdrive")
    assert DIFF.velocity is not None
    vx, vy = np.array([0.2, -0.1, 0.0]), np.array([0.05, 0.3, -0.2])
    cmd = DIFF.velocity(vx, vy, p)
    poses = np.array([[0.0, 0.0, 0.3], [1.0, 2.0, -1.0], [0.5, -0.5, 2.0]])
    # The point `offset` ahead of the axle moves, to first order in dt, at R(theta) (vx, vy).
    h = 1e-7
    ahead = lambda q: q[:, :2] + p.offset * np.column_stack([np.cos(q[:, 2]), np.sin(q[:, 2])])  # noqa: E731
    rate = (ahead(DIFF.step(poses, cmd, h, p)) - ahead(poses)) / h
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    np.testing.assert_allclose(rate, np.column_stack([vx * c - vy * s, vx * s + vy * c]), atol=1e-6)
