"""The drive registry: every robot model a profile may name (``drive: omni``), built-in or a user's.

A drive is what moves: the command space a robot realises, its actuator limits, the exact
kinematic step and how its URDF's joints are driven in physics. It is independent of the
integration mode (``integration kinematic|physics``): every drive has both. A drive is
registered once, under a unique name, with

- ``settings``: the profile keys of its own (``Setting``: default or required, dimension, range
  rule, meaning), read and checked with the profile (``fctl.scenario.robot``); ``joints``: the
  profile keys that name URDF joints (text);
- ``accepts``: the command kinds a law may output that it realises (``COMMANDS``: ``unicycle``
  (v, omega), ``velocity`` (vx, vy)); ``velocity`` maps through ``velocity`` (a function from a
  velocity command to the drive's ``DriveCommand``), and a drive without one refuses a velocity
  law at ``fctl check``; ``holonomic``: whether its commands carry a lateral speed ``vy``;
- ``saturate(cmd, prev, dt, limits, state) -> DriveCommand``: the command within the limits,
  ``prev`` the one applied last tick, ``limits`` the profile's values by attribute (one number
  for every robot or an (N,) array each), ``state`` a dict the drive keeps between ticks;
- ``step(poses, cmd, dt, limits) -> poses``: the exact pose after ``dt`` of the command held
  constant (kinematic integration);
- ``physics(scene, rows, profiles) -> Actuator``: the object that drives the robots ``rows`` of a
  built PyBullet scene (``command`` once per control tick, ``substep`` before each physics step).

Every function is vectorised over robots. The built-ins (``fctl.drives``, one module each) are
registered exactly like a user's; a mission loads a user's with ``use "file.py"`` and a profile
names it. Typical use::

    register_drive("glider", settings={"glide": Setting(1.0, "none", "positive")},
                   saturate=my_saturate, step=my_step, physics=my_actuator)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fctl.registry.laws import NAME_PATTERN, valid_name
from fctl.registry.table import Registry, RegistryError

FloatArray = NDArray[np.float64]
DEFAULT_DRIVE = "diffdrive"
# What a law outputs: (v, omega) in the robot's frame, or a velocity (vx, vy) of the robot's
# reference point, in the world or the robot's frame.
COMMANDS = ("unicycle", "velocity")
RULES = ("positive", "nonnegative", "any", "angle")


@dataclass(slots=True)
class DriveCommand:
    """One tick's command of every robot of a drive: forward speed ``v`` (m/s), lateral speed
    ``vy`` (m/s, to the left; zero for a non-holonomic drive) and turn rate ``omega`` (rad/s),
    all in the robot's frame, each (N,)."""

    v: FloatArray
    omega: FloatArray
    vy: FloatArray


@dataclass(frozen=True)
class Setting:
    """One profile key of a drive: its default (None: the profile must give it), dimension
    (``length``, ``speed``, ``angle``, ``angular_speed``, ``torque`` ..., for messages and
    the docs), range rule (``RULES``) and meaning."""

    default: float | None = None
    dim: str = "none"
    rule: str = "positive"
    doc: str = ""


class Actuator(Protocol):
    """What drives one drive's robots in a physics scene."""

    def command(self, cmd: DriveCommand) -> None:
        """Set the motors for this control tick's commands."""

    def substep(self) -> None:
        """Called before every physics step of the tick (most actuators do nothing)."""


SaturateFn = Callable[[DriveCommand, DriveCommand, float, Any, dict[str, Any]], DriveCommand]
StepFn = Callable[[FloatArray, DriveCommand, float, Any], FloatArray]
PhysicsFn = Callable[[Any, "NDArray[np.int64] | None", Sequence[Any]], Actuator]
# A velocity command (vx, vy) in the robot's frame -> the drive's command, per robot.
VelocityMap = Callable[[FloatArray, FloatArray, Any], DriveCommand]


@dataclass(frozen=True)
class Drive:
    name: str
    saturate: SaturateFn
    step: StepFn
    physics: PhysicsFn | None
    settings: Mapping[str, Setting] = field(default_factory=dict)
    joints: tuple[str, ...] = ()
    accepts: frozenset[str] = frozenset({"unicycle"})
    holonomic: bool = False
    velocity: VelocityMap | None = None
    refusal: str = ""  # why a velocity law is refused, for fctl check
    doc: str = ""
    origin: str = ""
    builtin: bool = False


BUILTIN_PACKAGE = "fctl.drives"
_DRIVES: Registry[Drive] = Registry("drive", BUILTIN_PACKAGE)


def register_drive(
    name: str,
    *,
    saturate: SaturateFn,
    step: StepFn,
    physics: PhysicsFn | None = None,
    settings: Mapping[str, Setting] | None = None,
    joints: Sequence[str] = (),
    accepts: Sequence[str] = ("unicycle",),
    holonomic: bool = False,
    velocity: VelocityMap | None = None,
    refusal: str = "",
    doc: str = "",
) -> Drive:
    """Register the drive ``name`` (a name is registered once only; the same file loaded again
    replaces its own). ``physics`` None: the drive runs in kinematic integration only."""
    origin, builtin = _DRIVES.origin_of(step)
    table = dict(settings or {})
    _check_declaration(name, table, tuple(joints), tuple(accepts), velocity)
    _DRIVES.check_free(name, origin, builtin)
    drive = Drive(
        name=name, saturate=saturate, step=step, physics=physics, settings=table,
        joints=tuple(joints), accepts=frozenset(accepts), holonomic=holonomic,
        velocity=velocity, refusal=refusal, doc=doc, origin=origin, builtin=builtin,
    )  # fmt: skip
    _DRIVES.put(name, drive)
    return drive


def _check_declaration(
    name: str, settings: Mapping[str, Setting], joints: tuple[str, ...], accepts: tuple[str, ...], velocity: Any
) -> None:
    if not isinstance(name, str) or not valid_name(name):
        raise RegistryError(f"a drive name must be {NAME_PATTERN}, got {name!r}")
    unknown = sorted(set(accepts) - set(COMMANDS))
    if unknown or "unicycle" not in accepts:
        raise RegistryError(
            f"drive {name!r}: accepts must hold 'unicycle' and only {', '.join(COMMANDS)}, got {list(accepts)}"
        )
    if "velocity" in accepts and velocity is None:
        raise RegistryError(f"drive {name!r} accepts velocity commands: give velocity=... to map them")
    for key, s in settings.items():
        if not valid_name(key):
            raise RegistryError(f"drive {name!r}: setting name must be {NAME_PATTERN}, got {key!r}")
        if not isinstance(s, Setting):
            raise RegistryError(f"drive {name!r}: setting {key!r} must be declared with Setting(...)")
        if s.rule not in RULES:
            raise RegistryError(f"drive {name!r}: setting {key!r}: rule must be one of {', '.join(RULES)}")
        if s.default is not None and not math.isfinite(float(s.default)):
            raise RegistryError(f"drive {name!r}: setting {key!r} needs a finite default")
    for key in joints:
        if not valid_name(key) or key in settings:
            raise RegistryError(f"drive {name!r}: joint key {key!r} must be a fresh name")


def get_drive(name: str) -> Drive:
    """The drive ``name``; a ``RegistryError`` with a did-you-mean for an unknown one."""
    return _DRIVES.get(name)


def drive_names() -> list[str]:
    return _DRIVES.names()


def all_drives() -> Mapping[str, Drive]:
    return _DRIVES.all()


def unregister_drive(name: str) -> None:
    """Remove a user's drive (tests and notebooks re-registering one); built-ins stay."""
    _DRIVES.unregister(name)


# ---- the drives of one team ------------------------------------------------------------------


class ProfileValues:
    """Each robot's value of a profile key, as an (N,) array, by attribute (``.v_max``)."""

    def __init__(self, profiles: Sequence[Any]) -> None:
        self._profiles = tuple(profiles)
        self._cache: dict[str, FloatArray] = {}

    def __getattr__(self, name: str) -> FloatArray:
        if name.startswith("_"):
            raise AttributeError(name)
        if name not in self._cache:
            self._cache[name] = np.array([float(getattr(p, name)) for p in self._profiles])
        return self._cache[name]


@dataclass
class DriveGroup:
    """The robots of a team that share a drive: ``rows`` (None: every robot), their profiles,
    their limits by attribute, and the state the drive's saturation keeps between ticks."""

    drive: Drive
    rows: NDArray[np.int64] | None
    profiles: tuple[Any, ...]
    limits: Any
    state: dict[str, Any] = field(default_factory=dict)


def drive_groups(scenario: Any) -> list[DriveGroup]:
    """A scenario's robots grouped by drive, in the order each drive first appears.

    A team of one drive is one group over every robot, its limits the team's profile (or each
    robot's, as (N,) arrays, when some robot has limits or a profile of its own): the
    arithmetic the engine did before drives were plug-ins.
    """
    profiles = scenario.robot_profiles()
    names = [p.drive for p in profiles]
    if len(set(names)) == 1:
        limits = ProfileValues(profiles) if scenario.profiles else scenario.robot
        return [DriveGroup(get_drive(names[0]), None, tuple(profiles), limits)]
    groups = []
    for name in dict.fromkeys(names):
        rows = np.array([i for i, n in enumerate(names) if n == name], dtype=np.int64)
        own = tuple(profiles[i] for i in rows)
        groups.append(DriveGroup(get_drive(name), rows, own, ProfileValues(own)))
    return groups


def _rows(cmd: DriveCommand, rows: NDArray[np.int64]) -> DriveCommand:
    return DriveCommand(cmd.v[rows], cmd.omega[rows], cmd.vy[rows])


def saturate_team(groups: Sequence[DriveGroup], cmd: DriveCommand, prev: DriveCommand, dt: float) -> DriveCommand:
    """Every robot's command within its drive's limits."""
    if len(groups) == 1 and groups[0].rows is None:
        g = groups[0]
        return g.drive.saturate(cmd, prev, dt, g.limits, g.state)
    v, omega, vy = np.zeros(len(prev.v)), np.zeros(len(prev.v)), np.zeros(len(prev.v))
    cmd = DriveCommand(np.asarray(cmd.v, dtype=float), np.asarray(cmd.omega, dtype=float), np.asarray(cmd.vy, dtype=float))
    for g in groups:
        assert g.rows is not None
        out = g.drive.saturate(_rows(cmd, g.rows), _rows(prev, g.rows), dt, g.limits, g.state)
        v[g.rows], omega[g.rows], vy[g.rows] = out.v, out.omega, out.vy
    return DriveCommand(v, omega, vy)


def step_team(groups: Sequence[DriveGroup], poses: FloatArray, cmd: DriveCommand, dt: float) -> FloatArray:
    """Every robot's pose after ``dt`` of its command, by its drive's exact kinematic step."""
    if len(groups) == 1 and groups[0].rows is None:
        g = groups[0]
        return g.drive.step(poses, cmd, dt, g.limits)
    out = np.empty_like(poses)
    for g in groups:
        assert g.rows is not None
        out[g.rows] = g.drive.step(poses[g.rows], _rows(cmd, g.rows), dt, g.limits)
    return out
