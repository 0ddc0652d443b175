"""Rebuilding a run's scene in a fresh PyBullet DIRECT client from its scene.json.

The world and robot profile come from the dicts the run recorded (``World.from_dict``,
``RobotProfile.from_dict``) and are built by ``fctl.sim.build`` with kinematic bodies, so the
renderer sees exactly the bodies the simulation ray-tested. Robots are recoloured in their
plot colours, so a render and a figure of one run agree on who is who.
"""

from __future__ import annotations

import importlib.util
import logging
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fctl.errors import ConfigError, FctlError
from fctl.geometry import FloatArray
from fctl.plot.style import robot_rgb
from fctl.results import RunData

log = logging.getLogger("fctl.render")

# Rendering needs no dynamics; these only satisfy build.connect.
_TIMESTEP = 1.0 / 240.0
_SOLVER_ITERATIONS = 1

_EGL_PROBE = (
    "import pybullet as p, importlib.util as u\n"
    "c = p.connect(p.DIRECT)\n"
    "spec = u.find_spec('eglRenderer')\n"
    "plugin = p.loadPlugin(spec.origin, '_eglRendererPlugin', physicsClientId=c)\n"
    "assert plugin >= 0\n"
    "p.getCameraImage(8, 8, renderer=p.ER_BULLET_HARDWARE_OPENGL, physicsClientId=c)\n"
)


def _profile_dict(scene: Mapping[str, Any], source: str) -> dict[str, Any]:
    robot = scene.get("robot")
    if not isinstance(robot, dict):
        raise ConfigError(
            "no robot profile recorded; cannot rebuild the scene", path=source, key="robot"
        )
    return _with_local_urdfs(robot, source, "robot")


def _with_local_urdfs(robot: Mapping[str, Any], source: str, where: str) -> dict[str, Any]:
    robot = dict(robot)
    for key in ("urdf", "kinematic_urdf"):
        ref = robot.get(key)
        if isinstance(ref, str):
            robot[key] = str(_recorded_urdf(ref, source, f"{where}.{key}"))
    return robot


def _own_profiles(run: RunData, source: str) -> list[Any] | None:
    """Each robot's profile in column order where the run recorded a mixed team, else None."""
    from fctl.results.scene import own_profiles
    from fctl.scenario.robot import RobotProfile

    own = own_profiles(run.scene)
    if own is None:
        return None
    out = []
    for rid in run.robots:
        index = int(rid) - 1
        if not 0 <= index < len(own):
            raise ConfigError(
                f"records no profile of robot {int(rid)}", path=source, key="robot_profiles"
            )
        where = f"robot_profiles[{index}]"
        out.append(RobotProfile.from_dict(_with_local_urdfs(own[index], source, where)))
    return out


def _recorded_urdf(ref: str, source: str, key: str) -> Path:
    """The URDF a scene.json names, only from this installation's data folders.

    A scene.json is data, often from another machine: the absolute path it records is used
    only when it lies inside the data root, like any reference of a mission. Otherwise (a run
    copied from elsewhere, or a path that points away) the file of the same name in robots/
    is the same robot.
    """
    from fctl.paths import resolve_reference

    try:
        return resolve_reference(ref, "urdf", None)
    except FctlError:
        pass
    try:
        return resolve_reference(Path(ref).name, "urdf", None)
    except FctlError:
        raise ConfigError(
            f"URDF {ref} is not in this installation's data folders", path=source, key=key,
            hint="set FCTL_DATA to the folder holding robots/",
        ) from None


def egl_works() -> bool:
    """Whether the EGL renderer plugin loads and renders here.

    Probed in a child process: on a machine without a usable EGL driver, loading the plugin
    can abort the whole process rather than fail politely.
    """
    if importlib.util.find_spec("eglRenderer") is None:
        return False
    try:
        result = subprocess.run([sys.executable, "-c", _EGL_PROBE], capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return result.returncode == 0


def _covering(world: Any, run: RunData) -> Any:
    """``world`` with bounds grown to every logged position, so the ground (sized from the
    bounds) lies under every robot instead of ending in a white band where one left them."""
    import dataclasses

    from fctl.scenario.world import Bounds

    x, y = run.x[np.isfinite(run.x)], run.y[np.isfinite(run.y)]
    if x.size == 0:
        return world
    # The ground is built from extent(margin=5), i.e. the bounds themselves when set.
    e = world.extent(margin=5.0)
    m = 5.0
    grown = Bounds(
        min(e.xmin, float(x.min()) - m),
        max(e.xmax, float(x.max()) + m),
        min(e.ymin, float(y.min()) - m),
        max(e.ymax, float(y.max()) + m),
    )
    return dataclasses.replace(world, bounds=grown)


class RenderScene:
    """A DIRECT client holding the run's world and robots; use as a context manager."""

    def __init__(self, run: RunData, use_egl: bool = False) -> None:
        from fctl.sim import build
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()
        from fctl.scenario.robot import RobotProfile
        from fctl.scenario.world import World

        source = str(run.path / "scene.json")
        world_dict = run.scene.get("world")
        if not isinstance(world_dict, dict):
            raise ConfigError(
                "no world recorded; cannot rebuild the scene", path=source, key="world"
            )
        world = _covering(World.from_dict(world_dict), run)
        profile = RobotProfile.from_dict(_profile_dict(run.scene, source))
        profiles = _own_profiles(run, source)
        self._p = p
        self._build = build
        self.client = build.connect(_TIMESTEP, _SOLVER_ITERATIONS)
        self.renderer = p.ER_TINY_RENDERER
        self._plugin = -1
        self._last = run.poses(0).copy()
        self._last[~np.isfinite(self._last)] = 0.0
        try:
            # The EGL renderer only draws shapes created after it is loaded.
            if use_egl:
                self._load_egl()
            self.scene = build.build_scene(
                self.client, world, profile, self._last, kinematic=True, profiles=profiles
            )
            for uid, rid in zip(self.scene.robots, run.robots, strict=True):
                r, g, b = robot_rgb(int(rid))
                colour = [r / 255.0, g / 255.0, b / 255.0, 1.0]
                for link in range(-1, p.getNumJoints(uid, physicsClientId=self.client)):
                    p.changeVisualShape(uid, link, rgbaColor=colour, physicsClientId=self.client)
        except BaseException:
            self.close()
            raise

    def _load_egl(self) -> None:
        p = self._p
        spec = importlib.util.find_spec("eglRenderer")
        if spec is None or spec.origin is None:
            log.warning("EGL renderer plugin not found; using the tiny renderer")
            return
        self._plugin = p.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=self.client)
        if self._plugin < 0:
            log.warning("EGL renderer plugin failed to load; using the tiny renderer")
            return
        self.renderer = p.ER_BULLET_HARDWARE_OPENGL

    def set_poses(self, poses: FloatArray) -> None:
        """Place every robot at (N, 3) poses; robots with a NaN pose keep their last one."""
        import numpy as np

        known = np.all(np.isfinite(poses), axis=1)
        self._last[known] = poses[known]
        self._build.write_poses(self.scene, self._last)

    def last_pose(self, column: int) -> FloatArray:
        """The pose robot ``column`` was last placed at (its last finite logged pose)."""
        return self._last[column]

    def image(
        self, view: tuple[float, ...], proj: tuple[float, ...], width: int, height: int
    ) -> Any:
        """The RGB image (height, width, 3) uint8 seen through ``view`` and ``proj``."""
        _, _, rgba, _, _ = self._p.getCameraImage(
            width,
            height,
            viewMatrix=view,
            projectionMatrix=proj,
            renderer=self.renderer,
            shadow=0,
            lightDirection=[0.4, -0.3, 1.0],
            physicsClientId=self.client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[..., :3]

    def close(self) -> None:
        p = self._p
        if p.isConnected(physicsClientId=self.client):
            if self._plugin >= 0:
                p.unloadPlugin(self._plugin, physicsClientId=self.client)
            p.disconnect(physicsClientId=self.client)

    def __enter__(self) -> RenderScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
