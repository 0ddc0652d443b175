"""The drive registry: declarations refused when malformed, profiles naming their drive, and a
new drive as one user file loaded by a mission's ``use`` (no edit to fctl)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.errors import ConfigError
from fctl.registry.drives import DriveCommand, Setting, drive_names, get_drive, register_drive
from fctl.registry.table import RegistryError
from fctl.scenario import named_profile
from fctl.scenario.robot import RobotProfile, load_profile

pytestmark = pytest.mark.usefixtures("forget_user_code")


def _keep(cmd: DriveCommand, prev: DriveCommand, dt: float, p: object, state: dict[str, object]) -> DriveCommand:
    return cmd


def _still(poses: np.ndarray, cmd: DriveCommand, dt: float, p: object) -> np.ndarray:
    return poses


def test_the_built_in_drives_are_registered() -> None:
    assert {"diffdrive", "omni", "ackermann"} <= set(drive_names())
    assert get_drive("omni").holonomic and not get_drive("ackermann").holonomic
    assert "velocity" in get_drive("diffdrive").accepts and "velocity" not in get_drive("ackermann").accepts


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"name": "2fast"}, "a drive name must be"),
        ({"name": "omni"}, "already taken"),
        ({"accepts": ("unicycle", "thrust")}, "accepts must hold"),
        ({"accepts": ("unicycle", "velocity")}, "give velocity="),
        ({"settings": {"gear": 2.0}}, "Setting(...)"),
        ({"settings": {"gear": Setting(1.0, rule="odd")}}, "rule must be one of"),
    ],
    ids=["bad-name", "taken", "unknown-command", "velocity-unmapped", "bare-setting", "bad-rule"],
)
def test_malformed_declarations_are_refused(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"name": "mine", "saturate": _keep, "step": _still, **kwargs}
    with pytest.raises(RegistryError, match=message.replace("(", r"\(").replace(")", r"\)")):
        register_drive(**args)  # type: ignore[arg-type]


def test_a_profile_without_a_drive_is_a_differential_drive_recorded_as_before() -> None:
    profile = named_profile("diffdrive")
    assert profile.drive == "diffdrive"
    record = profile.to_dict()
    assert "drive" not in record and "offset" not in record  # summary.json's robot as before drives
    assert RobotProfile.from_dict(record) == profile


def test_profiles_of_the_new_drives_round_trip_with_their_own_settings() -> None:
    car = named_profile("car")
    assert car.drive == "ackermann" and car.wheelbase == 0.25  # type: ignore[attr-defined]
    assert car.steer_max == pytest.approx(np.radians(30))  # type: ignore[attr-defined]
    assert RobotProfile.from_dict(car.to_dict()) == car
    assert RobotProfile.from_dict(named_profile("omni").to_dict()) == named_profile("omni")


def test_an_unknown_drive_is_a_located_error_with_a_suggestion(tmp_path: Path) -> None:
    text = (Path(named_profile("omni").source or "").read_text()).replace("drive: omni", "drive: omnni")
    (tmp_path / "x.yaml").write_text(text.replace("omni.urdf", str(named_profile("omni").urdf)).replace("omni_kinematic.urdf", str(named_profile("omni").kinematic_urdf)))
    with pytest.raises(ConfigError) as err:
        load_profile(tmp_path / "x.yaml")
    assert err.value.key == "drive" and "unknown drive 'omnni'" in err.value.message
    assert "omni" in (err.value.hint or "")


def test_a_drive_setting_is_checked_by_its_rule(tmp_path: Path) -> None:
    car = named_profile("car")
    text = Path(car.source or "").read_text().replace("wheelbase: 0.25", "wheelbase: -0.25")
    (tmp_path / "car.yaml").write_text(text.replace("car.urdf", str(car.urdf)).replace("car_kinematic.urdf", str(car.kinematic_urdf)))
    with pytest.raises(ConfigError) as err:
        load_profile(tmp_path / "car.yaml")
    assert err.value.key == "wheelbase" and "positive" in err.value.message


# A drive in one user file: it moves the robot sideways (to its left) at ``gear`` times the
# commanded speed and never turns. The profile next to the mission names it; the body is omni's.
CRAB = '''\
import numpy as np

from fctl.registry.drives import DriveCommand, Setting, register_drive


def saturate(cmd, prev, dt, p, state):
    v = np.clip(np.where(np.isfinite(cmd.v), cmd.v, 0.0), -p.v_max, p.v_max)
    return DriveCommand(v * p.gear, np.zeros_like(v), prev.vy)


def step(poses, cmd, dt, p):
    out = poses.copy()
    out[:, 0] -= cmd.v * dt * np.sin(poses[:, 2])
    out[:, 1] += cmd.v * dt * np.cos(poses[:, 2])
    return out


register_drive("crab", saturate=saturate, step=step, settings={"gear": Setting(1.0, "none", "positive", "speed ratio")})
'''

CRAB_MISSION = """\
use "crab.py"

robot crab
team 2 column spacing=1
dynamics kinematic
duration 5s
leader v=0.2 omega=0
obstacle enabled=off

drive v=0.2 omega=0
"""


def _crab_files(folder: Path) -> Path:
    (folder / "crab.py").write_text(CRAB)
    omni = Path(named_profile("omni").source or "").read_text()
    (folder / "crab.yaml").write_text(omni.replace("name: omni", "name: crab").replace("drive: omni", "drive: crab\ngear: 0.5"))
    mission = folder / "crab.mission"
    mission.write_text(CRAB_MISSION)
    return mission


def test_a_new_drive_is_one_user_file_loaded_by_use(tmp_path: Path) -> None:
    mission = _crab_files(tmp_path)
    assert main(["check", str(mission)]) == 0
    out = tmp_path / "run"
    assert main(["run", str(mission), "--no-plots", "--quiet", "--out", str(out)]) == 0
    with (out / "trajectory.csv").open(newline="") as fh:
        last = [r for r in csv.DictReader(fh) if float(r["t"]) == 5.0]
    # 0.2 m/s geared down to 0.1 m/s, sideways from heading 0: along +y, x unchanged.
    for row, x0 in zip(last, (0.0, -1.0), strict=True):
        assert float(row["x"]) == pytest.approx(x0, abs=1e-12)
        assert float(row["y"]) == pytest.approx(0.1 * 5.0, abs=1e-9)
        assert float(row["theta"]) == 0.0
    scene = json.loads((out / "scene.json").read_text())
    assert scene["robot"]["drive"] == "crab" and scene["robot"]["gear"] == 0.5


def test_a_user_drive_without_physics_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = _crab_files(tmp_path)
    code = main(["run", str(mission), "--no-plots", "--quiet", "--dynamics", "physics", "--out", str(tmp_path / "p")])
    assert code != 0
    assert "has no physics model" in capsys.readouterr().err


def test_a_mixed_team_of_drives_runs_in_both_integration_modes(tmp_path: Path) -> None:
    mission = tmp_path / "mixed.mission"
    mission.write_text(
        "robot diffdrive\nrobots 3, 4: profile car\nrobot 2: profile omni\n"
        "team column spacing=1.0 origin=(3, 0)\nleader v=0.1 omega=0\nduration 10s\n"
        "obstacle enabled=off\nserial d0=0.8 k=1\nexpect no collision\n"
    )
    for mode in ("kinematic", "physics"):
        out = tmp_path / mode
        assert main(["run", str(mission), "--no-plots", "--quiet", "--integration", mode, "--out", str(out)]) == 0
        per_robot = json.loads((out / "summary.json").read_text())["per_robot"]
        assert per_robot["3"]["profile"]["name"] == "car" and "wheel_speed_max" not in per_robot["3"]["profile"]
        assert per_robot["1"]["profile"]["wheel_speed_max"] == 16.0
