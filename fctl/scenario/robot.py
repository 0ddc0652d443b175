"""Robot profiles: the dimensions, limits and URDFs of one differential-drive robot type.

A profile is a YAML file next to its URDFs (``robots/diffdrive.yaml``). Every key is required;
lengths are metres, speeds m/s and rad/s, accelerations m/s^2 and rad/s^2, torque N m. The two
mounts may be left out; they then default to ``{x: 0.0, z: sensor_height}``::

    name: diffdrive
    urdf: diffdrive.urdf                    # wheeled multibody, for physics runs
    kinematic_urdf: diffdrive_kinematic.urdf  # one rigid link, for kinematic runs
    wheel_radius: 0.035
    track_width: 0.15                       # distance between the wheels' contact points
    radius: 0.128                           # circumscribed footprint radius
    height: 0.105
    v_max: 0.5
    omega_max: 4.0
    wheel_speed_max: 16.0                   # rad/s at the wheel
    accel_max: 1.0
    alpha_max: 8.0
    wheel_torque_max: 0.1                   # motor torque limit of each wheel
    left_wheel_joint: left_wheel_joint
    right_wheel_joint: right_wheel_joint
    sensor_height: 0.08                     # nominal height of the sensors above ground
    neighbour_mount: {x: 0.0, z: 0.09}      # x forward of the axle centre, z above ground
    obstacle_mount: {x: 0.095, z: 0.08}

URDF paths are relative to the YAML file (see ``fctl.paths.resolve_reference``) and are stored
absolute. Typical use::

    profile = load_profile(resolve_reference("diffdrive", "robots", None))
    w_left, w_right = profile.wheel_speeds(v, omega)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from fctl.errors import ConfigError, FctlError
from fctl.geometry import FloatArray
from fctl.paths import resolve_reference
from fctl.registry.drives import DEFAULT_DRIVE, Drive, Setting, get_drive
from fctl.registry.table import RegistryError
from fctl.scenario.yamlcheck import (
    MISSING,
    Key,
    Node,
    Schema,
    angle,
    check_keys,
    number,
    path_or_null,
    positive,
    read,
    schema_reader,
    text,
)
from fctl.yaml_load import load_yaml


@dataclass(frozen=True)
class SensorMount:
    """Where a sensor sits on the robot: ``x`` metres forward of the axle centre, ``z`` above ground."""

    x: float
    z: float


@dataclass(frozen=True)
class RobotProfile:
    """One robot type. Paths are absolute; see the module docstring for units."""

    name: str
    urdf: Path
    kinematic_urdf: Path
    wheel_radius: float
    track_width: float
    radius: float
    height: float
    v_max: float
    omega_max: float
    accel_max: float
    alpha_max: float
    sensor_height: float
    neighbour_mount: SensorMount
    obstacle_mount: SensorMount
    # The differential drive's own keys (``fctl.drives.diffdrive``), fields for the code that
    # reads them by name; another drive's profile leaves them at these values.
    wheel_speed_max: float = math.inf
    left_wheel_joint: str = ""
    right_wheel_joint: str = ""
    wheel_torque_max: float = 0.1
    source: Path | None = None
    # The drive model (``fctl.registry.drives``) and the values of its own settings and joint
    # keys that are not fields above, in its declaration's order.
    drive: str = DEFAULT_DRIVE
    settings: tuple[tuple[str, float], ...] = ()
    joints: tuple[tuple[str, str], ...] = ()

    def __getattr__(self, name: str) -> Any:
        # A drive's own setting or joint key reads like a field (``profile.wheelbase``).
        if name.startswith("__") or name in ("settings", "joints"):
            raise AttributeError(name)
        for key, value in (*self.settings, *self.joints):
            if key == name:
                return value
        # A profile made in code without the setting (dataclasses.replace, the constructor):
        # the drive's default, as a YAML profile that leaves it out has.
        try:
            setting = get_drive(self.drive).settings.get(name)
        except RegistryError:  # a user's drive no longer loaded
            raise AttributeError(name) from None
        if setting is not None and setting.default is not None:
            return float(setting.default)
        raise AttributeError(name)

    def with_values(self, **values: Any) -> RobotProfile:
        """This profile with some values replaced, fields and the drive's own settings alike."""
        own = dict(self.settings)
        fields = {key: value for key, value in values.items() if key not in own}
        own.update({key: float(value) for key, value in values.items() if key in own})
        return dataclasses.replace(self, **fields, settings=tuple(own.items()))

    def wheel_speeds(self, v: ArrayLike, omega: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Wheel angular speeds (rad/s, positive rolls forward) for body speeds ``(v, omega)``."""
        v_arr = np.asarray(v, dtype=float)
        half = 0.5 * self.track_width * np.asarray(omega, dtype=float)
        return (v_arr - half) / self.wheel_radius, (v_arr + half) / self.wheel_radius

    def body_velocity(self, w_left: ArrayLike, w_right: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Body speeds ``(v, omega)`` from wheel angular speeds; the inverse of ``wheel_speeds``."""
        left = np.asarray(w_left, dtype=float)
        right = np.asarray(w_right, dtype=float)
        v = 0.5 * self.wheel_radius * (right + left)
        omega = self.wheel_radius * (right - left) / self.track_width
        return v, omega

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dict; ``from_dict`` reads it back. A differential drive's has no
        ``drive`` key, as before drives were plug-ins."""
        drive = get_drive(self.drive)
        return {
            "name": self.name,
            **({} if self.drive == DEFAULT_DRIVE else {"drive": self.drive}),
            "urdf": str(self.urdf),
            "kinematic_urdf": str(self.kinematic_urdf),
            **{key: getattr(self, key) for key in _POSITIVE},
            # A setting at its default is left out (from_dict gives it back): a setting added to
            # a drive leaves the records of its profiles as they were.
            **{key: getattr(self, key) for key, s in drive.settings.items() if getattr(self, key) != s.default},
            **{key: getattr(self, key) for key in drive.joints},
            "neighbour_mount": {"x": self.neighbour_mount.x, "z": self.neighbour_mount.z},
            "obstacle_mount": {"x": self.obstacle_mount.x, "z": self.obstacle_mount.z},
            "source": None if self.source is None else str(self.source),
        }

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], *, base: Path | str | None = None, where: str = "<profile dict>"
    ) -> RobotProfile:
        """A profile from a dict: the one ``to_dict`` wrote, or one written in code (a user's
        drive's, ``{"drive": "glider", "glide": 2.0, ...}``), checked key by key like a YAML
        file, its drive's settings by their declarations (a ``ConfigError`` names ``where`` and
        the key). ``base``: the folder relative URDF paths are resolved against, as a file's
        folder is; without it they must be absolute and need not exist here (a ``scene.json``
        is often read on another machine, for plots)."""
        drive = _drive_of(Node(data, where))
        check_keys(data, (*_schema(drive), "source"), path=where)
        source = path_or_null(Node(data.get("source"), where, "source"))
        body = {key: value for key, value in data.items() if key != "source"}

        def absolute(ref: str, key: str) -> Path:
            path = Path(ref)
            if base is not None and not path.is_absolute():
                try:
                    return resolve_reference(ref, "urdf", Path(base))
                except FctlError as error:
                    raise ConfigError(error.message, path=where, key=key, hint=error.hint) from None
            if not path.is_absolute():
                raise ConfigError("must be an absolute path", path=where, key=key, hint="or give base=, the folder it is relative to")
            return path

        return _parse(body, where, absolute, None if source is None else Path(source))


# Keys every profile has, whatever its drive, that must hold a positive, finite number. The
# wheel radius is also the height of the base frame above the ground (every fctl URDF puts it
# at the driven wheels' axle).
_POSITIVE = (
    "wheel_radius",
    "track_width",
    "radius",
    "height",
    "v_max",
    "omega_max",
    "accel_max",
    "alpha_max",
    "sensor_height",
)


def load_profile(path: Path) -> RobotProfile:
    """Read and validate a robot profile YAML; raises ``ConfigError`` naming the file and key."""
    path = Path(path)
    where = str(path)
    data = load_yaml(path)
    base = path.resolve().parent

    def resolve(ref: str, key: str) -> Path:
        try:
            return resolve_reference(ref, "urdf", base)
        except FctlError as error:
            raise ConfigError(error.message, path=where, key=key, hint=error.hint) from None

    return _parse(data, where, resolve, path.resolve())


MOUNT: Schema = {"x": Key(number, required=True), "z": Key(number, required=True)}
PROFILE: Schema = {
    **{key: Key(positive, required=True) for key in _POSITIVE},
    "name": Key(text, required=True),
    "drive": Key(text, default=DEFAULT_DRIVE),
    "urdf": Key(text, required=True),
    "kinematic_urdf": Key(text, required=True),
    "neighbour_mount": Key(schema_reader(MOUNT)),
    "obstacle_mount": Key(schema_reader(MOUNT)),
}


def _setting_reader(setting: Setting) -> Callable[[Node], float]:
    """How a drive's setting is read: an angle may carry its unit (``30 deg``)."""

    def read_setting(node: Node) -> float:
        value = angle(node) if setting.dim == "angle" else number(node)
        if setting.rule == "positive" and not value > 0.0:
            raise node.fail(f"must be positive, got {value}")
        if setting.rule == "nonnegative" and not value >= 0.0:
            raise node.fail(f"must be >= 0, got {value}")
        return value

    return read_setting


def _drive_of(root: Node) -> Drive:
    """The drive a profile names (the differential drive when it names none)."""
    node = root.child("drive")
    name = DEFAULT_DRIVE if node.value is MISSING else text(node)
    try:
        return get_drive(name)
    except RegistryError as err:
        raise node.fail(err.message, hint=err.hint) from None


def _schema(drive: Drive) -> Schema:
    """The keys of a profile of ``drive``: every profile's, then the drive's own."""
    own = {
        key: Key(_setting_reader(s), required=s.default is None, default=s.default)
        for key, s in drive.settings.items()
    }
    return {**PROFILE, **own, **{key: Key(text, required=True) for key in drive.joints}}


def _mount(node: Node, value: Mapping[str, float] | None, height: float) -> SensorMount:
    """A sensor's mount; at the centre, at the sensor height, when the profile gives none."""
    if value is None:
        return SensorMount(x=0.0, z=height)
    if value["z"] <= 0.0:
        raise node.child("z").fail(f"must be above the ground, got {value['z']}")
    return SensorMount(x=value["x"], z=value["z"])


def _parse(
    data: Any, where: str, resolve: Callable[[str, str], Path], source: Path | None
) -> RobotProfile:
    root = Node(data, where)
    drive = _drive_of(root)
    m = read(root, _schema(drive), noun="a robot profile")
    sizes: dict[str, Any] = {key: m[key] for key in _POSITIVE}
    if sizes["radius"] < 0.5 * sizes["track_width"]:
        raise root.child("radius").fail(
            f"the footprint radius {sizes['radius']} is smaller than half the track width "
            f"{sizes['track_width']}: the wheels would stick out of the footprint"
        )
    named: dict[str, str] = {}
    for key in drive.joints:
        if m[key] in named:
            raise root.child(key).fail(f"names the same joint as {named[m[key]]}")
        named[m[key]] = key
    # A drive's key that is a field of RobotProfile fills it; the others are kept by name.
    own = {key: m[key] for key in (*drive.settings, *drive.joints)}
    fields: dict[str, Any] = {key: value for key, value in own.items() if key in _FIELDS}
    height = sizes["sensor_height"]
    return RobotProfile(
        name=m["name"],
        urdf=resolve(m["urdf"], "urdf"),
        kinematic_urdf=resolve(m["kinematic_urdf"], "kinematic_urdf"),
        neighbour_mount=_mount(root.child("neighbour_mount"), m["neighbour_mount"], height),
        obstacle_mount=_mount(root.child("obstacle_mount"), m["obstacle_mount"], height),
        source=source,
        drive=drive.name,
        settings=tuple((k, float(v)) for k, v in own.items() if k in drive.settings and k not in _FIELDS),
        joints=tuple((k, str(v)) for k, v in own.items() if k in drive.joints and k not in _FIELDS),
        **sizes,
        **fields,
    )


_FIELDS = frozenset(f.name for f in dataclasses.fields(RobotProfile))
