"""fctl.scenario.robot: loading and validating robot profiles, and the wheel kinematics."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from fctl.errors import ConfigError
from fctl.scenario.robot import RobotProfile, SensorMount, load_profile

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile(ROBOTS / "diffdrive.yaml")


def test_the_shipped_profile_loads(profile: RobotProfile) -> None:
    assert profile.name == "diffdrive"
    assert profile.urdf == ROBOTS / "diffdrive.urdf" and profile.urdf.is_absolute()
    assert profile.kinematic_urdf == ROBOTS / "diffdrive_kinematic.urdf"
    assert profile.wheel_radius == 0.035 and profile.track_width == 0.15
    # the footprint is the 0.18 m square chassis
    assert profile.radius == pytest.approx(math.hypot(0.09, 0.09), abs=1e-3)
    assert profile.neighbour_mount == SensorMount(x=0.0, z=0.09)
    assert profile.obstacle_mount == SensorMount(x=0.095, z=0.08)
    assert profile.source == ROBOTS / "diffdrive.yaml"
    # full speed ahead is within the wheels' reach
    assert profile.wheel_speed_max * profile.wheel_radius >= profile.v_max


def test_the_ideal_profile_is_the_same_robot_with_larger_limits(profile: RobotProfile) -> None:
    ideal = load_profile(ROBOTS / "ideal.yaml")
    for key in (
        "urdf",
        "kinematic_urdf",
        "wheel_radius",
        "track_width",
        "radius",
        "height",
        "sensor_height",
    ):
        assert getattr(ideal, key) == getattr(profile, key), key
    for key in ("v_max", "omega_max", "wheel_speed_max", "accel_max", "alpha_max"):
        assert getattr(ideal, key) >= 100 * getattr(profile, key), key


def test_to_dict_is_json_safe_and_round_trips(profile: RobotProfile) -> None:
    data = json.loads(json.dumps(profile.to_dict()))
    assert RobotProfile.from_dict(data) == profile


def test_from_dict_validates_but_needs_no_files(profile: RobotProfile) -> None:
    data = profile.to_dict() | {"urdf": "/nowhere/robot.urdf"}
    assert RobotProfile.from_dict(data).urdf == Path("/nowhere/robot.urdf")
    with pytest.raises(ConfigError, match="absolute"):
        RobotProfile.from_dict(profile.to_dict() | {"urdf": "robot.urdf"})
    with pytest.raises(ConfigError) as caught:
        RobotProfile.from_dict(profile.to_dict() | {"v_max": -1.0})
    assert caught.value.key == "v_max"


def test_wheel_speeds_and_body_velocity_are_inverse(profile: RobotProfile) -> None:
    rng = np.random.default_rng(1)
    v = rng.uniform(-0.5, 0.5, 50)
    omega = rng.uniform(-3, 3, 50)
    w_left, w_right = profile.wheel_speeds(v, omega)
    assert w_left.shape == (50,)
    v2, omega2 = profile.body_velocity(w_left, w_right)
    np.testing.assert_allclose(v2, v, atol=1e-12)
    np.testing.assert_allclose(omega2, omega, atol=1e-12)


def test_wheel_speeds_known_values(profile: RobotProfile) -> None:
    # straight: both wheels v / r; turning in place: opposite, omega * L / 2 / r
    w_left, w_right = profile.wheel_speeds(0.35, 0.0)
    assert float(w_left) == pytest.approx(10.0) and float(w_right) == pytest.approx(10.0)
    w_left, w_right = profile.wheel_speeds(0.0, 1.0)
    assert float(w_right) == pytest.approx(0.075 / 0.035) and float(w_left) == pytest.approx(
        -0.075 / 0.035
    )


# ---- validation: every error names the file and the key ----


def _base() -> dict[str, Any]:
    data = yaml.safe_load((ROBOTS / "diffdrive.yaml").read_text())
    # absolute URDF paths inside the data root, so the profile can live in a temporary folder
    data["urdf"] = str(ROBOTS / "diffdrive.urdf")
    data["kinematic_urdf"] = str(ROBOTS / "diffdrive_kinematic.urdf")
    return data


def _write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


CASES = [
    # (change, key, message fragment, hint)
    (
        lambda d: d.update(wheel_radus=d.pop("wheel_radius")),
        "wheel_radus",
        "unknown key",
        "did you mean wheel_radius?",
    ),
    (lambda d: d.pop("track_width"), "track_width", "missing key", None),
    (lambda d: d.update(radius=-0.1), "radius", "must be positive", None),
    (lambda d: d.update(height=0), "height", "must be positive", None),
    (lambda d: d.update(v_max=float("nan")), "v_max", "must be finite", None),
    (lambda d: d.update(accel_max=float("inf")), "accel_max", "must be finite", None),
    (lambda d: d.update(omega_max=True), "omega_max", "must be a number", None),
    (lambda d: d.update(wheel_speed_max="16"), "wheel_speed_max", "must be a number", None),
    (lambda d: d.update(name=""), "name", "non-empty text", None),
    (lambda d: d.update(radius=0.05), "radius", "smaller than half the track width", None),
    (
        lambda d: d.update(right_wheel_joint="left_wheel_joint"),
        "right_wheel_joint",
        "same joint",
        None,
    ),
    (lambda d: d.update(urdf="diffdrve.urdf"), "urdf", "no urdf file", "did you mean diffdrive?"),
    (lambda d: d.update(kinematic_urdf="../../etc/passwd"), "kinematic_urdf", "path escapes", None),
    (lambda d: d.update(urdf="/etc/hostname"), "urdf", "path escapes", None),
    (
        lambda d: d["neighbour_mount"].update(y=0.0),
        "neighbour_mount.y",
        "unknown key",
        "known keys: x, z",
    ),
    (lambda d: d["obstacle_mount"].update(z=-0.1), "obstacle_mount.z", "above the ground", None),
    (lambda d: d.update(obstacle_mount=[0.1, 0.08]), "obstacle_mount", "must be a mapping", None),
]
IDS = [
    "unknown-key",
    "missing",
    "negative",
    "zero",
    "nan",
    "inf",
    "bool",
    "text-number",
    "empty-name",
    "footprint",
    "same-joint",
    "missing-urdf",
    "escape",
    "absolute-escape",
    "mount-key",
    "mount-z",
    "mount-type",
]


@pytest.mark.parametrize(("change", "key", "fragment", "hint"), CASES, ids=IDS)
def test_validation_errors_name_file_and_key(
    tmp_path: Path, change: Any, key: str, fragment: str, hint: str | None
) -> None:
    data = _base()
    change(data)
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as caught:
        load_profile(path)
    error = caught.value
    assert error.path == str(path) and error.key == key
    assert fragment in error.message
    if hint is not None:
        assert error.hint == hint
    assert str(error).startswith(f"{path}: {key}: error:")


def test_mounts_default_to_the_sensor_height(tmp_path: Path) -> None:
    data = _base()
    del data["neighbour_mount"], data["obstacle_mount"]
    loaded = load_profile(_write(tmp_path, data))
    assert (
        loaded.neighbour_mount == loaded.obstacle_mount == SensorMount(0.0, data["sensor_height"])
    )


def test_urdf_paths_are_relative_to_the_yaml(tmp_path: Path) -> None:
    data = _base()
    (tmp_path / "mine.urdf").write_text((ROBOTS / "diffdrive.urdf").read_text())
    data["urdf"] = "mine.urdf"
    assert load_profile(_write(tmp_path, data)).urdf == (tmp_path / "mine.urdf").resolve()


def test_a_profile_must_be_a_mapping(tmp_path: Path) -> None:
    path = _write(tmp_path, [1, 2])
    with pytest.raises(ConfigError, match="must be a mapping"):
        load_profile(path)


# ---- a user's drive's profile built in code --------------------------------------------------


@pytest.fixture
def glider(forget_user_code: None) -> None:
    """A drive of the test's own with two settings: one required, one with a default."""
    from fctl.registry.drives import DriveCommand, Setting, register_drive

    def keep(cmd: DriveCommand, prev: DriveCommand, dt: float, p: Any, state: dict[str, Any]) -> DriveCommand:
        return cmd

    register_drive(
        "glider", saturate=keep, step=lambda poses, cmd, dt, p: poses,
        settings={"glide": Setting(None, "length", "positive", "glide ratio"), "trim": Setting(0.5, "angle", "any", "trim")},
    )  # fmt: skip


def _glider_profile(**changes: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "name": "kite", "drive": "glider", "urdf": "diffdrive.urdf", "kinematic_urdf": "diffdrive_kinematic.urdf",
        "wheel_radius": 0.035, "track_width": 0.15, "radius": 0.13, "height": 0.1, "v_max": 0.5,
        "omega_max": 4.0, "accel_max": 1.0, "alpha_max": 8.0, "sensor_height": 0.08, "glide": 2.0,
    }  # fmt: skip
    data.update(changes)
    return {k: v for k, v in data.items() if v is not None}


ROBOTS = Path(__file__).resolve().parents[2] / "robots"


@pytest.mark.usefixtures("glider")
def test_a_user_drive_s_profile_is_built_in_code_with_its_settings_read() -> None:
    kite = RobotProfile.from_dict(_glider_profile(trim="10 deg"), base=ROBOTS)
    assert kite.drive == "glider" and kite.glide == 2.0  # type: ignore[attr-defined]
    assert kite.trim == pytest.approx(math.radians(10))  # type: ignore[attr-defined]
    assert kite.urdf == ROBOTS / "diffdrive.urdf"
    assert RobotProfile.from_dict(_glider_profile(), base=ROBOTS).trim == 0.5  # type: ignore[attr-defined]


@pytest.mark.usefixtures("glider")
@pytest.mark.parametrize(
    "changes, key, message",
    [
        ({"glide": -1.0}, "glide", "must be positive"),
        ({"glide": None}, "glide", "missing key"),
        ({"glid": 2.0}, "glid", "unknown key 'glid'"),
        ({"trim": "ten"}, "trim", "angle"),
        ({"urdf": "nowhere.urdf"}, "urdf", "nowhere.urdf"),
        ({"drive": "glidr"}, "drive", "unknown drive 'glidr'"),
    ],
    ids=["out-of-range", "required", "unknown-key", "not-an-angle", "missing-urdf", "unknown-drive"],
)
def test_a_user_drive_s_profile_in_code_is_checked_key_by_key(changes: dict[str, Any], key: str, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        RobotProfile.from_dict(_glider_profile(**changes), base=ROBOTS, where="kite profile")
    assert err.value.key == key and message in str(err.value) and err.value.path == "kite profile"


@pytest.mark.usefixtures("glider")
def test_without_a_base_a_profile_in_code_needs_absolute_urdf_paths() -> None:
    with pytest.raises(ConfigError, match="must be an absolute path") as err:
        RobotProfile.from_dict(_glider_profile())
    assert err.value.key == "urdf" and "base=" in (err.value.hint or "")
