"""Velocity laws (``register_law(command="velocity")``) on each drive: an omni robot realises
(vx, vy) directly, a differential drive through its off-axis point, a car refuses it at
``fctl check``; a mode blending a velocity law with a unicycle law blends their drive commands."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from drive_support import UNLIMITED, profile

import fctl
from fctl.automaton.model import Mode, Term, single_mode
from fctl.cli import main
from fctl.errors import ParameterError
from fctl.registry.laws import LawInputs, Param, register_law
from fctl.scenario import ConstantReference, Scenario, Team, named_world

pytestmark = pytest.mark.usefixtures("forget_user_code")

DT = 1 / 20.0  # the default control rate
SPEED = Param(0.0, "speed")


def _glide(x: LawInputs, p: Mapping[str, np.ndarray]) -> tuple[Any, Any]:
    return p["vx"], p["vy"]


def _orbit(x: LawInputs, p: Mapping[str, np.ndarray]) -> tuple[Any, Any]:
    a = p["rate"] * x.t
    return -p["speed"] * np.sin(a), p["speed"] * np.cos(a)


@pytest.fixture
def laws(forget_user_code: None) -> None:
    """glide: a constant world velocity; glide_body: the same in the robot's frame; drift: the
    parallel slot's glide; orbit: a world velocity turning at ``rate`` (sampled each tick)."""
    needs = ()  # they read nothing: the lost-target policy leaves them alone
    register_law("glide", params={"vx": SPEED, "vy": SPEED}, needs=needs, command="velocity", frame="world")(_glide)
    register_law("glide_body", params={"vx": SPEED, "vy": SPEED}, needs=needs, command="velocity")(_glide)
    register_law("drift", params={"vx": SPEED, "vy": SPEED}, slot="parallel", needs=needs, command="velocity")(_glide)
    register_law("orbit", params={"speed": SPEED, "rate": Param(0.0, "rate")}, needs=needs, command="velocity", frame="world")(_orbit)


def _run(robot: Any, start: tuple[float, float, float], *terms: Term, duration: float = 10.0) -> np.ndarray:
    """Poses (T, 3) of robot 2 (a follower) under the mode of ``terms``; the leader stands."""
    sc = Scenario(
        world=named_world("empty"), robot=robot, team=Team(poses=((0.0, 0.0, 0.0), start), targets=(-1, 0)),
        reference=ConstantReference(0.0, 0.0), automaton=single_mode(Mode("go", terms)),
        dynamics="kinematic", duration=duration,
    )  # fmt: skip
    return np.asarray(fctl.simulate(sc).poses)[:, 1, :]


def _times(poses: np.ndarray, dt: float = DT) -> np.ndarray:
    return dt * np.arange(len(poses))


@pytest.mark.usefixtures("laws")
@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5], ids=["east", "north-east", "south-west"])
def test_an_omni_robot_follows_a_world_velocity_on_a_straight_line_keeping_its_heading(heading: float) -> None:
    poses = _run(profile("omni", **UNLIMITED), (1.0, 2.0, heading), Term("glide", (("vx", 0.1), ("vy", -0.05))))
    t = _times(poses)
    np.testing.assert_allclose(poses[:, 0], 1.0 + 0.1 * t, atol=1e-12)
    np.testing.assert_allclose(poses[:, 1], 2.0 - 0.05 * t, atol=1e-12)
    np.testing.assert_allclose(poses[:, 2], heading, atol=1e-15)


@pytest.mark.usefixtures("laws")
def test_a_body_frame_velocity_is_turned_by_the_heading() -> None:
    poses = _run(profile("omni", **UNLIMITED), (1.0, 2.0, 0.7), Term("glide_body", (("vx", 0.1), ("vy", 0.05))))
    t, c, s = _times(poses), math.cos(0.7), math.sin(0.7)
    np.testing.assert_allclose(poses[:, 0], 1.0 + t * (0.1 * c - 0.05 * s), atol=1e-12)
    np.testing.assert_allclose(poses[:, 1], 2.0 + t * (0.1 * s + 0.05 * c), atol=1e-12)


@pytest.mark.usefixtures("laws")
def test_an_omni_robot_under_a_turning_velocity_drives_the_closed_form_polygon_of_its_circle() -> None:
    # The velocity V (-sin(w t), cos(w t)) sampled at t_k = k dt and held for a tick: the points
    # p_K = p0 + V dt sum_k<K e^{i(w k dt + pi/2)}, on the circle of radius V dt / (2 sin(w dt / 2))
    # about p0 + i V dt / (1 - e^{i w dt}) (V / w = 0.4 m as dt -> 0).
    speed, rate = 0.2, 0.5
    poses = _run(profile("omni", **UNLIMITED), (1.0, 2.0, 0.3), Term("orbit", (("speed", speed), ("rate", rate))), duration=20.0)
    step = np.exp(1j * rate * DT)
    k = np.arange(len(poses))
    expected = (1.0 + 2.0j) + 1j * speed * DT * (1 - step**k) / (1 - step)
    np.testing.assert_allclose(poses[:, 0] + 1j * poses[:, 1], expected, atol=1e-12)
    centre = (1.0 + 2.0j) + 1j * speed * DT / (1 - step)
    radius = speed * DT / (2 * math.sin(rate * DT / 2))
    np.testing.assert_allclose(np.abs(poses[:, 0] + 1j * poses[:, 1] - centre), radius, atol=1e-12)
    assert radius == pytest.approx(speed / rate, rel=1e-4)
    np.testing.assert_allclose(poses[:, 2], 0.3, atol=1e-15)


def _diffdrive(offset: float) -> Any:
    return profile("diffdrive", **UNLIMITED, wheel_speed_max=1e3, offset=offset)


@pytest.mark.usefixtures("laws")
def test_a_differential_drive_aligned_with_the_velocity_drives_it_exactly() -> None:
    heading = math.atan2(-0.05, 0.1)
    poses = _run(_diffdrive(0.1), (1.0, 2.0, heading), Term("glide", (("vx", 0.1), ("vy", -0.05))))
    t = _times(poses)
    np.testing.assert_allclose(poses[:, 0], 1.0 + 0.1 * t, atol=1e-12)
    np.testing.assert_allclose(poses[:, 1], 2.0 - 0.05 * t, atol=1e-12)
    np.testing.assert_allclose(poses[:, 2], heading, atol=1e-12)


def _look_ahead_error(offset: float, control_rate: float) -> tuple[float, float]:
    """Largest distance of the look-ahead point from p0 + u t, and of the heading from the
    closed form tan((th - psi) / 2) = tan((th0 - psi) / 2) exp(-|u| t / l), over 10 s."""
    u = np.array([0.1, 0.05])
    psi, start = math.atan2(u[1], u[0]), (1.0, 2.0, math.atan2(u[1], u[0]) + math.radians(60))
    robot = _diffdrive(offset)
    sc = Scenario(
        world=named_world("empty"), robot=robot, team=Team(poses=((0.0, 0.0, 0.0), start), targets=(-1, 0)),
        reference=ConstantReference(0.0, 0.0),
        automaton=single_mode(Mode("go", (Term("glide", (("vx", u[0]), ("vy", u[1]))),))),
        dynamics="kinematic", duration=10.0,
    )  # fmt: skip
    rates = dataclasses.replace(sc.timing, control_rate=control_rate, log_rate=control_rate, check_rate=control_rate, physics_rate=control_rate * 6)
    poses = np.asarray(fctl.simulate(dataclasses.replace(sc, timing=rates)).poses)[:, 1, :]
    t = _times(poses, 1 / control_rate)
    point = poses[:, :2] + offset * np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    p0 = np.array(start[:2]) + offset * np.array([math.cos(start[2]), math.sin(start[2])])
    path_error = float(np.max(np.hypot(*(point - (p0 + np.outer(t, u))).T)))
    phi = 2 * np.arctan(math.tan((start[2] - psi) / 2) * np.exp(-np.hypot(*u) * t / offset))
    heading_error = float(np.max(np.abs(np.angle(np.exp(1j * (poses[:, 2] - psi - phi))))))
    return path_error, heading_error


@pytest.mark.usefixtures("laws")
def test_a_differential_drive_s_look_ahead_point_follows_the_velocity_to_first_order_in_dt() -> None:
    # In continuous time the off-axis point moves at exactly (vx, vy) and the heading turns into
    # the velocity by the closed form; a command held over a tick moves the point on an arc of
    # its own, so the kinematic run is that closed form to first order in the period.
    path_20, heading_20 = _look_ahead_error(0.1, 20.0)
    path_40, heading_40 = _look_ahead_error(0.1, 40.0)
    assert path_20 < 3e-3 and heading_20 < 0.03
    assert path_40 == pytest.approx(path_20 / 2, rel=0.1)
    assert heading_40 == pytest.approx(heading_20 / 2, rel=0.1)


@pytest.mark.usefixtures("laws")
def test_a_blend_maps_each_term_to_the_drive_then_mixes_the_commands() -> None:
    # beta_a = 0.25 of the serial unicycle term (v 0.2, omega 0) and 0.75 of the parallel
    # velocity term (0, 0.1) in the robot's frame (eq. (12) without avoidance): the omni twist
    # (0.05, 0.075, 0).
    mode = Mode("go", (Term("drive", (("v", 0.2), ("omega", 0.0))), Term("drift", (("vx", 0.0), ("vy", 0.1)))), beta_a=0.25)
    sc = Scenario(
        world=named_world("empty"), robot=profile("omni", **UNLIMITED), team=Team(poses=((0.0, 0.0, 0.0), (1.0, 2.0, 0.5)), targets=(-1, 0)),
        reference=ConstantReference(0.0, 0.0), automaton=single_mode(mode), dynamics="kinematic", duration=5.0,
    )  # fmt: skip
    poses = np.asarray(fctl.simulate(sc).poses)[:, 1, :]
    t, c, s = _times(poses), math.cos(0.5), math.sin(0.5)
    np.testing.assert_allclose(poses[:, 0], 1.0 + t * (0.05 * c - 0.075 * s), atol=1e-12)
    np.testing.assert_allclose(poses[:, 1], 2.0 + t * (0.05 * s + 0.075 * c), atol=1e-12)


@pytest.mark.usefixtures("laws")
def test_a_scenario_built_in_code_with_a_velocity_law_on_a_car_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"law 'glide' outputs a velocity .* robot 2 .* drive 'ackermann'"):
        _run(profile("car"), (1.0, 2.0, 0.0), Term("glide", (("vx", 0.1), ("vy", 0.0))))


# ---- fctl check ---------------------------------------------------------------------------

LAWS = '''\
from fctl.registry.laws import Param, register_law


@register_law("glide", params={"vx": Param(0.0, "speed"), "vy": Param(0.0, "speed")}, needs=(), command="velocity", frame="world")
def glide(x, p):
    return p["vx"], p["vy"]
'''


def _mission(folder: Path, team: str) -> Path:
    (folder / "laws.py").write_text(LAWS)
    mission = folder / "m.mission"
    mission.write_text(f'use "laws.py"\n\n{team}team 4 column spacing=1\nobstacle enabled=off\nduration 5s\n\nglide vx=0.1 vy=0\n')
    return mission


@pytest.mark.parametrize(
    "team, robots",
    [("robot car\n", "robots 2, 3, 4"), ("robot diffdrive\nrobots 3, 4: profile car\n", "robots 3, 4")],
    ids=["car-team", "mixed-team"],
)
def test_fctl_check_refuses_a_velocity_law_on_a_car_at_the_law(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], team: str, robots: str
) -> None:
    mission = _mission(tmp_path, team)
    assert main(["check", str(mission)]) == 2
    err = capsys.readouterr().err
    line = mission.read_text().splitlines().index("glide vx=0.1 vy=0") + 1
    assert f"{mission}:{line}:1: error: law 'glide' outputs a velocity (vx, vy), which {robots} cannot follow: drive 'ackermann'" in err
    assert "a car cannot move sideways" in err


@pytest.mark.parametrize("team", ["robot omni\n", "robot diffdrive\nrobots 3, 4: profile omni\n"], ids=["omni", "diffdrive-and-omni"])
def test_fctl_check_accepts_a_velocity_law_on_drives_that_map_it(tmp_path: Path, team: str) -> None:
    assert main(["check", str(_mission(tmp_path, team))]) == 0
