"""What a run's scene.json says: the sensors' settings, the world's outlines, the limits of a
figure. Plain numbers and ``fctl.scenario.world`` only: reading a run never imports the
simulator."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fctl.errors import ConfigError
from fctl.results.files import MAX_MAGNITUDE, FloatArray

if TYPE_CHECKING:
    from fctl.results.rundir import RunData

# Defaults of fctl.scenario.spec.NeighbourSensor / ObstacleSensor, used when scene.json predates a
# setting; duplicated as plain numbers so reading a run never imports the simulator.
DEFAULT_NEIGHBOUR = {"range": 3.0, "fov": math.radians(240.0)}
DEFAULT_OBSTACLE = {"rays": 16, "fov": math.radians(180.0), "range": 1.5, "enabled": True}
DEFAULT_ROBOT_RADIUS = 0.1
MAX_RAYS = 1024


@dataclass(frozen=True)
class NeighbourFov:
    """The neighbour sensor's footprint: a wedge of ``fov`` rad around the heading, ``range`` m."""

    range: float
    fov: float


@dataclass(frozen=True)
class ObstacleFan:
    """The obstacle ray fan: ``rays`` rays spread over ``fov`` rad around the heading."""

    rays: int
    fov: float
    range: float
    enabled: bool


@dataclass(frozen=True)
class WorldGeometry:
    """Obstacle outlines in metres: closed (K, 2) polygons, (x, y, r) circles, optional bounds."""

    polygons: tuple[FloatArray, ...]
    circles: tuple[tuple[float, float, float], ...]
    bounds: tuple[float, float, float, float] | None  # (xmin, ymin, xmax, ymax)


def sensor_settings(scene: Mapping[str, Any], name: str) -> dict[str, Any]:
    """One sensor's settings (``neighbour`` or ``obstacle``) from scene.json, or {}."""
    # scene.json keeps sensors under "sensors": {"neighbour": ..., "obstacle": ...}; accept the
    # settings at the top level too, as a hand-written scene.json may have them.
    sensors = scene.get("sensors", {})
    found = sensors.get(name) if isinstance(sensors, dict) else None
    if found is None:
        found = scene.get(name)
    return dict(found) if isinstance(found, dict) else {}


def robot_radius(scene: Mapping[str, Any]) -> float:
    """The robot profile's radius (m) from scene.json."""
    robot = scene.get("robot")
    if isinstance(robot, dict) and "radius" in robot:
        return float(robot["radius"])
    return DEFAULT_ROBOT_RADIUS


def own_profiles(scene: Mapping[str, Any]) -> list[dict[str, Any]] | None:
    """Each robot's profile (robot i + 1 at index i) where the team is mixed, else None.

    A run of a mixed team records them as ``robot_profiles`` beside the team's ``robot``; older
    runs and one-profile teams have only ``robot``, which then holds for every robot.
    """
    found = scene.get("robot_profiles")
    if isinstance(found, list) and found and all(isinstance(p, dict) for p in found):
        return found
    return None


def robot_radii(scene: Mapping[str, Any], robots: Sequence[int]) -> FloatArray:
    """Each robot's footprint radius (m), for the robot ids ``robots`` (columns of a run)."""
    team = robot_radius(scene)
    own = own_profiles(scene)
    return np.array([_own(own, rid, "radius", team) for rid in robots], dtype=float)


def mount_offsets(scene: Mapping[str, Any], sensor: str, robots: Sequence[int]) -> FloatArray:
    """Each robot's ``mount_offset`` (m), for the robot ids ``robots``."""
    team = mount_offset(scene, sensor)
    own = own_profiles(scene)
    return np.array([_own(own, rid, f"{sensor}_mount", team) for rid in robots], dtype=float)


def _own(own: list[dict[str, Any]] | None, rid: int, key: str, team: float) -> float:
    if own is None or not 1 <= rid <= len(own) or key not in own[rid - 1]:
        return team
    value = own[rid - 1][key]
    if isinstance(value, dict):  # a mount: how far forward of the centre
        return float(value.get("x", 0.0))
    return float(value)


def mount_offset(scene: Mapping[str, Any], sensor: str) -> float:
    """How far forward of the robot's centre a sensor sits (m): ``neighbour`` or ``obstacle``."""
    robot = scene.get("robot")
    mount = robot.get(f"{sensor}_mount") if isinstance(robot, dict) else None
    return float(mount.get("x", 0.0)) if isinstance(mount, dict) else 0.0


def neighbour_fov(scene: Mapping[str, Any]) -> NeighbourFov:
    """The neighbour sensor's range and field of view from scene.json."""
    s = {**DEFAULT_NEIGHBOUR, **sensor_settings(scene, "neighbour")}
    return NeighbourFov(range=float(s["range"]), fov=float(s["fov"]))


def obstacle_fan(scene: Mapping[str, Any]) -> ObstacleFan:
    """The obstacle ray fan's settings from scene.json."""
    s = {**DEFAULT_OBSTACLE, **sensor_settings(scene, "obstacle")}
    return ObstacleFan(
        rays=int(s["rays"]), fov=float(s["fov"]), range=float(s["range"]), enabled=bool(s["enabled"])
    )


def check_scene_numbers(scene: Mapping[str, Any], where: str) -> None:
    """The numbers of scene.json that figures use directly, bounded like a world's."""
    robot = scene.get("robot")
    if isinstance(robot, dict) and "radius" in robot:
        _bounded(robot["radius"], where, "robot.radius", positive=True)
    for i, own in enumerate(own_profiles(scene) or []):
        if "radius" in own:
            _bounded(own["radius"], where, f"robot_profiles[{i}].radius", positive=True)
    for name in ("neighbour", "obstacle"):
        settings = sensor_settings(scene, name)
        for key in ("range", "fov"):
            if key in settings:
                _bounded(settings[key], where, f"sensors.{name}.{key}", positive=True)
        if "rays" in settings:
            rays = _bounded(settings["rays"], where, f"sensors.{name}.rays", positive=True)
            if rays > MAX_RAYS or rays != int(rays):
                raise ConfigError(
                    f"must be a whole number from 1 to {MAX_RAYS}", path=where, key=f"sensors.{name}.rays"
                )


def _bounded(value: Any, where: str, key: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"must be a number, got {type(value).__name__}", path=where, key=key)
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not (abs(number) <= MAX_MAGNITUDE) or (positive and number <= 0):
        raise ConfigError(
            f"must be a {'positive ' if positive else ''}number within ±{MAX_MAGNITUDE:g}",
            path=where,
            key=key,
        )
    return number


def world_geometry(scene: Mapping[str, Any], source: str = "scene.json") -> WorldGeometry:
    """Obstacle outlines of the run's world through ``fctl.scenario.world.World`` (no PyBullet use).

    A scene without a world is an empty world: a run's paths can still be drawn.
    """
    world_dict = scene.get("world")
    if not isinstance(world_dict, dict):
        return WorldGeometry((), (), None)
    from fctl.scenario.world import World  # the one definition of a world's shapes

    world = World.from_dict(world_dict)
    polygons, circles = world.outlines()
    b = world.bounds
    return WorldGeometry(
        polygons=tuple(np.asarray(p, dtype=float).reshape(-1, 2) for p in polygons),
        circles=tuple((float(x), float(y), float(r)) for x, y, r in circles),
        bounds=None if b is None else (float(b.xmin), float(b.ymin), float(b.xmax), float(b.ymax)),
    )


def run_limits(
    run: RunData, geometry: WorldGeometry, margin: float
) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) covering every pose and every obstacle, plus ``margin``.

    The world's bounds are not used as limits: a figure cut to them would silently drop a
    robot that left them (figures draw the bounds instead, and the run records an
    ``out_of_bounds`` event).
    """
    xs = [run.x[np.isfinite(run.x)]]
    ys = [run.y[np.isfinite(run.y)]]
    for p in geometry.polygons:
        xs.append(p[:, 0])
        ys.append(p[:, 1])
    for x, y, r in geometry.circles:
        xs.append(np.array([x - r, x + r]))
        ys.append(np.array([y - r, y + r]))
    all_x = np.concatenate(xs)
    all_y = np.concatenate(ys)
    if all_x.size == 0:
        return -1.0, 1.0, -1.0, 1.0
    lo_x, hi_x = all_x.min() - margin, all_x.max() + margin
    lo_y, hi_y = all_y.min() - margin, all_y.max() + margin
    return float(lo_x), float(hi_x), float(lo_y), float(hi_y)
