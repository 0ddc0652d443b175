"""A law's declared command (``register_law(command=..., frame=...)``) and what it becomes on
each drive (``fctl.registry.commands``): declarations refused when malformed, the frame
rotation and each built-in drive's rule, the robots a refusal names."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fctl.registry.commands import refusals, to_drive
from fctl.registry.drives import DriveGroup, get_drive
from fctl.registry.laws import get_law, register_law
from fctl.registry.table import RegistryError
from fctl.scenario import named_profile

pytestmark = pytest.mark.usefixtures("forget_user_code")


def _zero(x: Any, p: Any) -> tuple[float, float]:
    return 0.0, 0.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"command": "twist"}, "command must be 'unicycle' or 'velocity'"),
        ({"command": "velocity", "frame": "map"}, "frame must be one of body, world"),
        ({"frame": "world"}, "a unicycle command .* is always in the robot's frame"),
    ],
    ids=["unknown-command", "unknown-frame", "world-unicycle"],
)
def test_malformed_command_declarations_are_refused(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(RegistryError, match=message):
        register_law("mine", **kwargs)(_zero)


def test_a_law_is_a_body_frame_unicycle_law_unless_it_says_otherwise() -> None:
    assert (get_law("serial").output, get_law("serial").frame) == ("unicycle", "body")
    register_law("mine", command="velocity", frame="world")(_zero)
    assert (get_law("mine").output, get_law("mine").frame) == ("velocity", "world")


def _group(drive: str, profile: str, rows: Any = None) -> DriveGroup:
    p = named_profile(profile)
    return DriveGroup(get_drive(drive), rows, (p,), p)


HEADING = np.array([0.0, 0.7, -2.5])
VX, VY = np.array([0.1, 0.1, -0.2]), np.array([0.05, -0.3, 0.0])


def test_a_world_velocity_is_turned_into_the_robot_s_frame_on_an_omni_base() -> None:
    v, omega, vy = to_drive([_group("omni", "omni")], VX, VY, HEADING, "world")
    c, s = np.cos(HEADING), np.sin(HEADING)
    np.testing.assert_allclose(v, VX * c + VY * s, rtol=1e-15)
    np.testing.assert_allclose(vy, -VX * s + VY * c, rtol=1e-15)
    assert not omega.any()
    # Turned back by the heading it is the world velocity again.
    np.testing.assert_allclose(v * c - vy * s, VX, atol=1e-15)
    np.testing.assert_allclose(v * s + vy * c, VY, atol=1e-15)


def test_a_differential_drive_drives_its_off_axis_point() -> None:
    robot = named_profile("diffdrive")
    v, omega, vy = to_drive([_group("diffdrive", "diffdrive")], VX, VY, None, "body")
    np.testing.assert_array_equal(v, VX)
    np.testing.assert_allclose(omega, VY / robot.offset)  # type: ignore[attr-defined]
    assert robot.offset == 0.1 and not vy.any()  # type: ignore[attr-defined]
    # The velocity of the point l ahead of the axle, (v cos th - l omega sin th, ...), is (vx, vy).
    v, omega, _ = to_drive([_group("diffdrive", "diffdrive")], VX, VY, HEADING, "world")
    c, s = np.cos(HEADING), np.sin(HEADING)
    point = (v * c - 0.1 * omega * s, v * s + 0.1 * omega * c)
    np.testing.assert_allclose(point, (VX, VY), atol=1e-15)


def test_a_mixed_team_maps_each_robot_by_its_own_drive() -> None:
    groups = [_group("omni", "omni", np.array([0, 2])), _group("ackermann", "car", np.array([1]))]
    v, omega, vy = to_drive(groups, VX, VY, HEADING, "body")
    np.testing.assert_array_equal(v, [VX[0], 0.0, VX[2]])
    np.testing.assert_array_equal(vy, [VY[0], 0.0, VY[2]])
    assert not omega.any()


def test_a_refusal_names_the_robots_of_the_drive_that_cannot_follow() -> None:
    register_law("mine", command="velocity")(_zero)
    register_law("dodge", command="velocity", slot="avoid")(_zero)
    car, diff = get_drive("ackermann"), get_drive("diffdrive")
    team = [car, diff, car, car]
    (found,) = refusals([get_law("mine"), get_law("serial")], team, leader_avoids=True)
    assert found.robots == (2, 3) and found.drive is car  # the leader (row 0) runs no tracking law
    assert found.message.startswith("law 'mine' outputs a velocity (vx, vy), which robots 3, 4 cannot follow")
    assert "cannot move sideways" in found.hint
    (avoiding,) = refusals([get_law("dodge")], team, leader_avoids=True)
    assert avoiding.robots == (0, 2, 3)  # an avoiding leader runs the avoidance law
    assert refusals([get_law("dodge")], [car, diff], leader_avoids=False) == []  # a car leader that never avoids
