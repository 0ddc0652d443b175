"""Bodies in PyBullet: a client, the ground, the world's obstacles and a team of robots.

Two kinds of team. Physics: the wheeled URDF, wheels driven by velocity motors (``drive``),
poses read back with ``read_poses``. Kinematic: the one-link URDF as fixed-base bodies, placed
each tick with ``write_poses``; being fixed, no physics step moves them, and rays and
``getClosestPoints`` see them where they were put. A mixed team (``profiles``, one per robot)
loads each robot from its own profile's URDF.

PyBullet reports and resets a body's base at its centre of mass, not at its URDF frame. The
poses here are always the URDF base frame's (the axle centre of the fctl robots), converted
through the base's inertial offset, which ``BuiltScene`` carries.

Typical use::

    client = connect(timestep=1 / 120, solver_iterations=20)
    scene = build_scene(client, world, profile, poses, kinematic=False)
    drive(scene, *profile.wheel_speeds(v, omega), max_force=profile.wheel_torque_max)
    p.stepSimulation(physicsClientId=client)
    poses = read_poses(scene)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from fctl import fast
from fctl.errors import ConfigError, FctlError, ParameterError, did_you_mean
from fctl.geometry import FloatArray
from fctl.paths import check_urdf
from fctl.registry.drives import DEFAULT_DRIVE
from fctl.scenario.robot import RobotProfile
from fctl.scenario.world import Polygon, World
from fctl.sim.quiet import import_pybullet

# The first import prints a build-time banner from C; imported through fctl it does not.
p = import_pybullet()

GRAVITY = 9.81
# Combined with the URDFs' own coefficients by product: the ground contributes 1.0, so the
# wheels grip with their rubber's 1.0 and the caster slides with its 0.0.
GROUND_FRICTION = 1.0
# The profile's wheel radius and track width must match the URDF to this fraction: the
# controllers convert (v, omega) to wheel speeds with the profile's numbers.
GEOMETRY_TOLERANCE = 0.01
# Teams up to this size read their poses in Python floats (``_base_poses_scalar``): twenty array
# operations cost more than the robots' arithmetic done one float at a time below ~64 robots
# (an ad hoc timeit: 4 robots 45 -> 8.5 us, 32 robots 62 -> 42 us, 64 about even).
SCALAR_POSES_MAX = 32

# Render colours (RGBA), one per obstacle kind so pictures tell them apart.
GROUND_RGBA = (0.93, 0.93, 0.90, 1.0)
WALL_RGBA = (0.55, 0.55, 0.58, 1.0)
BOX_RGBA = (0.80, 0.52, 0.25, 1.0)
CYLINDER_RGBA = (0.25, 0.62, 0.45, 1.0)
POLYGON_RGBA = (0.62, 0.45, 0.72, 1.0)
# The ground's visual is a thin slab under z = 0 (the collision plane is infinite).
GROUND_VISUAL_DEPTH = 0.01

_ROBOT_FLAGS = (
    p.URDF_USE_INERTIA_FROM_FILE
    # A true cylinder rolls smoothly; PyBullet's default hull approximation of URDF cylinders
    # rests on a facet edge and rolls on a polygon (yaw-rate ripple of 2 % in our tests).
    | p.URDF_USE_IMPLICIT_CYLINDER
    # Identical robots share one set of graphics shapes: halves the load time of a team.
    | p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES
)


@dataclass(frozen=True)
class BuiltScene:
    """Body ids of one built scene, and what reading and writing poses needs.

    ``left_joint`` / ``right_joint`` are the wheel joint indices (the same in every robot of
    one profile; robot 0's in a mixed team), -1 in kinematic scenes. ``base_z`` is the height of the robots' base frame above the ground.
    ``com_offset`` is the base's centre of mass in the base frame (PyBullet's base pose).
    A mixed team (robots of several profiles) has per-robot values of what differs between its
    bodies in the ``*_each`` fields, one entry per robot; they are None where every robot shares
    the scalar field's value, so a one-profile scene reads and writes poses as before.
    """

    client: int
    ground: int | None
    obstacles: tuple[int, ...]
    robots: tuple[int, ...]
    left_joint: int
    right_joint: int
    kinematic: bool = False
    base_z: float = 0.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    com_orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    base_z_each: tuple[float, ...] | None = None
    com_offset_each: tuple[tuple[float, float, float], ...] | None = None
    com_orientation_each: tuple[tuple[float, float, float, float], ...] | None = None
    wheel_joints_each: tuple[tuple[int, int], ...] | None = None


def connect(timestep: float, solver_iterations: int) -> int:
    """A new DIRECT client with gravity and a fixed time step; returns its id.

    The caller disconnects it (``p.disconnect(physicsClientId=client)``).
    """
    if not (timestep > 0.0 and math.isfinite(timestep)):
        raise ParameterError("timestep", f"must be a positive number of seconds, got {timestep}")
    if (
        isinstance(solver_iterations, bool)
        or not isinstance(solver_iterations, int)
        or solver_iterations < 1
    ):
        raise ParameterError(
            "solver_iterations", f"must be a positive integer, got {solver_iterations!r}"
        )
    client = p.connect(p.DIRECT)
    if client < 0:
        raise FctlError("PyBullet could not start a DIRECT client")
    configure(client, timestep, solver_iterations)
    return client


def configure(client: int, timestep: float, solver_iterations: int) -> None:
    """Gravity and the physics settings of ``connect`` on an empty client: a new one, or one
    emptied with ``resetSimulation``, which puts them back to PyBullet's defaults."""
    p.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=client)
    p.setPhysicsEngineParameter(
        fixedTimeStep=timestep,
        numSolverIterations=solver_iterations,
        # Same inputs, same run: overlapping pairs are processed in a fixed order.
        deterministicOverlappingPairs=1,
        physicsClientId=client,
    )


def build_scene(
    client: int,
    world: World,
    profile: RobotProfile,
    poses: ArrayLike,
    kinematic: bool,
    profiles: Sequence[RobotProfile] | None = None,
) -> BuiltScene:
    """Create the ground (if the world has one), the obstacles and one robot per pose.

    ``poses`` is (N, 3) of (x, y, theta) for the robots' base frames. Obstacles are static
    bodies whose collision shapes are their exact geometry. Physics robots start at rest with
    their wheel motors off; kinematic robots are fixed-base bodies of the kinematic URDF.
    ``profiles`` (one per robot) builds a mixed team, each robot from its own profile's URDF;
    without it every robot is ``profile``'s.
    """
    start = _poses(poses, "poses")
    if profiles is not None and len(profiles) != len(start):
        raise ParameterError("profiles", f"has {len(profiles)} profiles for {len(start)} robots")
    if profiles is not None and all(_body(q) == _body(profile) for q in profiles):
        profiles = None  # one body (limits may differ): the scene of a one-profile team, exactly
    ground = _ground(client, world) if world.ground else None
    obstacles = _obstacles(client, world)
    if profiles is not None:
        return _mixed_team(client, ground, obstacles, profiles, start, kinematic)
    urdf = profile.kinematic_urdf if kinematic else profile.urdf
    # PyBullet opens the URDF's meshes itself: they are checked against the data folders first.
    check_urdf(Path(urdf))
    base_z = profile.wheel_radius  # both fctl URDFs put the base frame at the axle
    robots: list[int] = []
    for x, y, theta in start:
        robots.append(_load_robot(client, urdf, (x, y, base_z), theta, kinematic))
    left = right = -1
    com_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    com_orn: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    if robots:
        com_pos, com_orn = _inertial_frame(client, robots[0])
    if not kinematic and robots and profile.drive == DEFAULT_DRIVE:
        # Another drive finds and prepares its own joints (its actuator, fctl.registry.drives).
        left, right = _wheel_joints(client, robots[0], profile)
        for body in robots:
            _prepare_wheeled(client, body, left, right)
    return BuiltScene(
        client=client,
        ground=ground,
        obstacles=obstacles,
        robots=tuple(robots),
        left_joint=left,
        right_joint=right,
        kinematic=kinematic,
        base_z=base_z,
        com_offset=com_pos,
        com_orientation=com_orn,
    )


def _mixed_team(
    client: int,
    ground: int | None,
    obstacles: tuple[int, ...],
    profiles: Sequence[RobotProfile],
    start: FloatArray,
    kinematic: bool,
) -> BuiltScene:
    """The robots of a mixed team, each from its own profile; what differs is kept per robot."""
    robots: list[int] = []
    base_z: list[float] = []
    com: list[tuple[tuple[float, float, float], tuple[float, float, float, float]]] = []
    joints: list[tuple[int, int]] = []
    # Loading, the inertial frame and the wheel checks are per profile, not per robot.
    frames: dict[tuple[Any, ...], tuple[Any, ...]] = {}
    for (x, y, theta), profile in zip(start, profiles, strict=True):
        urdf = profile.kinematic_urdf if kinematic else profile.urdf
        key = _body(profile)
        if key not in frames:
            check_urdf(Path(urdf))
        z = profile.wheel_radius  # both fctl URDFs of a profile put the base frame at the axle
        body = _load_robot(client, urdf, (x, y, z), theta, kinematic)
        wheeled = not kinematic and profile.drive == DEFAULT_DRIVE
        if key not in frames:
            wheels = _wheel_joints(client, body, profile) if wheeled else (-1, -1)
            frames[key] = (*_inertial_frame(client, body), wheels)
        com_pos, com_orn, wheels = frames[key]
        if wheeled:
            _prepare_wheeled(client, body, *wheels)
        robots.append(body)
        base_z.append(z)
        com.append((com_pos, com_orn))
        joints.append(wheels)

    def each(values: list[Any]) -> tuple[Any, ...] | None:
        return None if all(v == values[0] for v in values) else tuple(values)

    return BuiltScene(
        client=client,
        ground=ground,
        obstacles=obstacles,
        robots=tuple(robots),
        left_joint=joints[0][0],
        right_joint=joints[0][1],
        kinematic=kinematic,
        base_z=base_z[0],
        com_offset=com[0][0],
        com_orientation=com[0][1],
        base_z_each=each(base_z),
        com_offset_each=each([c[0] for c in com]),
        com_orientation_each=each([c[1] for c in com]),
        wheel_joints_each=each(joints),
    )


def _body(profile: RobotProfile) -> tuple[Any, ...]:
    """What a robot's body in the scene is made of (its limits and sensors are not)."""
    return (
        profile.urdf, profile.kinematic_urdf, profile.wheel_radius, profile.track_width,
        profile.left_wheel_joint, profile.right_wheel_joint, profile.drive, profile.joints,
    )  # fmt: skip


def _load_robot(
    client: int, urdf: Path, position: tuple[float, float, float], theta: float, kinematic: bool
) -> int:
    try:
        return int(
            p.loadURDF(
                str(urdf),
                basePosition=position,
                baseOrientation=_yaw_quaternion(theta),
                useFixedBase=kinematic,
                flags=_ROBOT_FLAGS,
                physicsClientId=client,
            )
        )
    except p.error as error:
        raise ConfigError(f"PyBullet could not load the URDF: {error}", path=str(urdf)) from None


def _inertial_frame(
    client: int, body: int
) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The base's centre of mass and inertial orientation in its URDF frame."""
    info = p.getDynamicsInfo(body, -1, physicsClientId=client)
    com_pos = (float(info[3][0]), float(info[3][1]), float(info[3][2]))
    com_orn = (float(info[4][0]), float(info[4][1]), float(info[4][2]), float(info[4][3]))
    return com_pos, com_orn


def drive(
    scene: BuiltScene, w_left: ArrayLike, w_right: ArrayLike, max_force: float | FloatArray
) -> None:
    """Set every robot's wheel motors to the target speeds (N,) in rad/s, torque-limited to
    ``max_force`` N m (one for all, or one per robot); takes effect at the next physics step."""
    if scene.kinematic:
        raise ParameterError("scene", "a kinematic scene has no wheels to drive; use write_poses")
    n = len(scene.robots)
    left = _vector(w_left, n, "w_left")
    right = _vector(w_right, n, "w_right")
    if isinstance(max_force, np.ndarray) or scene.wheel_joints_each is not None:
        _drive_each(scene, left, right, np.broadcast_to(np.asarray(max_force, dtype=float), (n,)))
        return
    if not (max_force > 0.0 and math.isfinite(max_force)):
        raise ParameterError("max_force", f"must be a positive torque in N m, got {max_force}")
    joints = [scene.left_joint, scene.right_joint]
    forces = [max_force, max_force]
    for body, wl, wr in zip(scene.robots, left.tolist(), right.tolist(), strict=True):
        p.setJointMotorControlArray(
            body,
            joints,
            p.VELOCITY_CONTROL,
            targetVelocities=[wl, wr],
            forces=forces,
            physicsClientId=scene.client,
        )


def _drive_each(scene: BuiltScene, left: FloatArray, right: FloatArray, forces: FloatArray) -> None:
    """``drive`` for robots with their own wheel joints and motor torques (a mixed team)."""
    if not np.all((forces > 0.0) & np.isfinite(forces)):
        raise ParameterError("max_force", f"must be positive torques in N m, got {forces}")
    joints = scene.wheel_joints_each or ((scene.left_joint, scene.right_joint),) * len(left)
    for body, pair, wl, wr, force in zip(
        scene.robots, joints, left.tolist(), right.tolist(), forces.tolist(), strict=True
    ):
        p.setJointMotorControlArray(
            body,
            list(pair),
            p.VELOCITY_CONTROL,
            targetVelocities=[wl, wr],
            forces=[force, force],
            physicsClientId=scene.client,
        )


def read_poses(scene: BuiltScene) -> FloatArray:
    """The robots' base-frame poses (N, 3) of (x, y, yaw), yaw in (-pi, pi]."""
    n = len(scene.robots)
    get = p.getBasePositionAndOrientation
    client = scene.client
    if n <= SCALAR_POSES_MAX and scene.com_orientation_each is None and scene.com_offset_each is None:
        scalars, axle = _inertial_scalars(scene.com_orientation, scene.com_offset)
        return _base_poses_scalar([get(body, physicsClientId=client) for body in scene.robots], scalars, axle)
    # One pass over PyBullet's tuples into one (N, 7) array of (position, quaternion): this
    # runs every control tick, and filling rows one by one cost more than the maths below.
    state = np.fromiter(
        chain.from_iterable(
            pos + orn for pos, orn in (get(body, physicsClientId=client) for body in scene.robots)
        ),
        dtype=float,
        count=7 * n,
    ).reshape(n, 7)
    pos = state[:, :3]
    quat = state[:, 3:]
    # base frame = centre-of-mass frame composed with the inverse of the inertial frame; the
    # same products and sums, in the same order, as _multiply and _rotate on rows, so the poses
    # are those bit for bit (tests/sim/test_build.py compares them), in a dozen array operations
    # instead of some seventy.
    if scene.com_orientation_each is None and scene.com_offset_each is None:
        factors, offset = _inertial_constants(scene.com_orientation, scene.com_offset)
        frame_q = _multiply_constant(quat, factors)
        frame_pos = pos - _rotate_constant(frame_q, offset)
    else:  # a mixed team: each robot's own inertial frame, row by row
        inv_q = _conjugate(np.asarray(scene.com_orientation_each or scene.com_orientation, dtype=float))
        frame_q = _multiply(quat, np.broadcast_to(inv_q, quat.shape))
        com = np.asarray(scene.com_offset_each or scene.com_offset)
        frame_pos = pos - _rotate(frame_q, np.broadcast_to(com, pos.shape))
    x, y, z, w = frame_q.T
    out = np.empty((n, 3))
    out[:, :2] = frame_pos[:, :2]
    out[:, 2] = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return out


@lru_cache(maxsize=64)
def _base_heights(n: int, base_z: float | tuple[float, ...]) -> FloatArray:
    # Every robot's base height as an (N,) array for fctl.fast's twin, built once per scene.
    z = np.ascontiguousarray(np.broadcast_to(np.asarray(base_z, dtype=float), (n,)))
    z.flags.writeable = False
    return z


def write_poses(scene: BuiltScene, poses: ArrayLike) -> None:
    """Put every robot's base frame at (x, y, yaw) (N, 3), upright at ``base_z``.

    Meant for kinematic scenes; in physics scenes it teleports the robots and stops them.
    """
    target = _poses(poses, "poses")
    n = len(target)
    if n != len(scene.robots):
        raise ParameterError("poses", f"has {n} rows for {len(scene.robots)} robots")
    frame_pos, frame_q = np.empty((n, 3)), np.zeros((n, 4))
    _base_frames(target, _base_heights(n, scene.base_z_each or scene.base_z), frame_pos, frame_q)
    if _plain_frames(scene):
        # The usual case (the kinematic URDF's inertial frame is its link frame): nothing to
        # compose, and this runs every control tick.
        com_pos, com_q = frame_pos, frame_q
    else:
        com_pos = frame_pos + _rotate(
            frame_q,
            np.broadcast_to(np.asarray(scene.com_offset_each or scene.com_offset), frame_pos.shape),
        )
        orientation = scene.com_orientation_each or scene.com_orientation
        com_q = _multiply(
            frame_q, np.broadcast_to(np.asarray(orientation, dtype=float), frame_q.shape)
        )
    _reset_bases(scene, com_pos, com_q)


class PoseWriter:
    """``write_poses`` into one kinematic scene every tick: the same numbers and PyBullet calls,
    with the scene's constants and the two frame buffers (positions, quaternions) built once.
    Poses it cannot take as they are (another shape or dtype, non-finite values, a centre of
    mass off the link frame) go through ``write_poses`` itself, its checks and errors included."""

    def __init__(self, scene: BuiltScene) -> None:
        self.scene = scene
        n = len(scene.robots)
        self._shape = (n, 3)
        self._direct = scene.kinematic and _plain_frames(scene)
        self._heights = _base_heights(n, scene.base_z_each or scene.base_z)
        # The buffers only live until .tolist() below: nothing keeps them between ticks.
        self._pos, self._quat = np.empty((n, 3)), np.zeros((n, 4))

    def __call__(self, poses: FloatArray) -> None:
        if not (self._direct and type(poses) is np.ndarray and poses.dtype is _FLOAT64 and poses.shape == self._shape):
            write_poses(self.scene, poses)
            return
        if fast.ON:
            tw: Any = fast.twins
            finite = tw.base_frames_into(poses, self._heights, self._pos, self._quat)
        else:
            finite = _all_finite(poses)
            if finite:
                _base_frames(poses, self._heights, self._pos, self._quat)
        if not finite:
            write_poses(self.scene, poses)  # its error
            return
        _reset_bases(self.scene, self._pos, self._quat)


    def stepped(self, poses: FloatArray, v: FloatArray, omega: FloatArray, dt: float) -> FloatArray | None:
        """The unicycle's poses after ``dt`` (``integrate_unicycle``), written as ``__call__``
        writes them, the step and the frames in one compiled call; None where that call does not
        apply (no twins, frames off the link frame, poses or commands of another kind)."""
        if not (fast.ON and self._direct and type(poses) is np.ndarray and poses.dtype is _FLOAT64 and poses.shape == self._shape):
            return None
        if not (type(v) is np.ndarray and type(omega) is np.ndarray):
            return None
        tw: Any = fast.twins
        new = np.empty(self._shape)
        if not tw.step_frames(poses, v, omega, float(dt), self._heights, new, self._pos, self._quat):
            write_poses(self.scene, new)  # its error
            return new
        _reset_bases(self.scene, self._pos, self._quat)
        return new


_FLOAT64 = np.dtype(np.float64)


def _all_finite(x: FloatArray) -> bool:
    """np.isfinite(x).all(); a few values in Python, where a numpy reduction costs more than them."""
    if x.size <= 48:
        return all(map(math.isfinite, x.ravel().tolist()))
    return bool(np.isfinite(x).all())


def _plain_frames(scene: BuiltScene) -> bool:
    """Whether every robot's inertial frame is its link frame (base pose = PyBullet's pose)."""
    return (
        scene.com_offset_each is None
        and scene.com_orientation_each is None
        and scene.com_offset == (0.0, 0.0, 0.0)
        and scene.com_orientation == (0.0, 0.0, 0.0, 1.0)
    )


def _base_frames(target: FloatArray, heights: FloatArray, pos: FloatArray, quat: FloatArray) -> None:
    """Fill ``pos`` (N, 3) with (x, y, base height) and ``quat`` (N, 4, zeros in its first two
    columns) with the yaw quaternions (0, 0, sin(yaw/2), cos(yaw/2))."""
    if fast.ON:
        tw: Any = fast.twins
        tw.base_frames_into(target, heights, pos, quat)
        return
    half = 0.5 * target[:, 2]
    # Each column from a contiguous array, as column_stack filled it.
    quat[:, 2] = np.sin(half)
    quat[:, 3] = np.cos(half)
    pos[:, :2] = target[:, :2]
    pos[:, 2] = heights


def _reset_bases(scene: BuiltScene, com_pos: FloatArray, com_q: FloatArray) -> None:
    """Every robot's centre-of-mass pose into PyBullet (and, in physics scenes, its velocity to zero)."""
    reset, client = p.resetBasePositionAndOrientation, scene.client
    for body, position, quat in zip(scene.robots, com_pos.tolist(), com_q.tolist(), strict=True):
        reset(body, position, quat, physicsClientId=client)
        if not scene.kinematic:
            p.resetBaseVelocity(body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=client)


# ---- the pieces of a scene ----


def _ground(client: int, world: World) -> int:
    extent = world.extent(margin=5.0)
    half = (
        0.5 * (extent.xmax - extent.xmin),
        0.5 * (extent.ymax - extent.ymin),
        0.5 * GROUND_VISUAL_DEPTH,
    )
    centre = (0.5 * (extent.xmin + extent.xmax), 0.5 * (extent.ymin + extent.ymax), -half[2])
    collision = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    visual = p.createVisualShape(
        p.GEOM_BOX,
        halfExtents=half,
        visualFramePosition=centre,
        rgbaColor=GROUND_RGBA,
        physicsClientId=client,
    )
    body = p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=collision,
        baseVisualShapeIndex=visual,
        physicsClientId=client,
    )
    p.changeDynamics(
        body,
        -1,
        lateralFriction=GROUND_FRICTION,
        rollingFriction=0.0,
        spinningFriction=0.0,
        restitution=0.0,
        physicsClientId=client,
    )
    return body


def _obstacles(client: int, world: World) -> tuple[int, ...]:
    # Shapes are shared between obstacles of the same kind and size (worlds with thousands of
    # obstacles usually repeat a few); the cache lives only as long as this call.
    shapes: dict[tuple[object, ...], tuple[int, int]] = {}

    def box_shape(half: tuple[float, float, float], rgba: tuple[float, ...]) -> tuple[int, int]:
        key = ("box", half, rgba)
        if key not in shapes:
            shapes[key] = (
                p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client),
                p.createVisualShape(
                    p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client
                ),
            )
        return shapes[key]

    def cylinder_shape(radius: float, height: float) -> tuple[int, int]:
        key = ("cylinder", radius, height)
        if key not in shapes:
            shapes[key] = (
                p.createCollisionShape(
                    p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client
                ),
                p.createVisualShape(
                    p.GEOM_CYLINDER,
                    radius=radius,
                    length=height,
                    rgbaColor=CYLINDER_RGBA,
                    physicsClientId=client,
                ),
            )
        return shapes[key]

    def place(shape: tuple[int, int], x: float, y: float, z: float, yaw: float) -> int:
        return p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=shape[0],
            baseVisualShapeIndex=shape[1],
            basePosition=(x, y, z),
            baseOrientation=_yaw_quaternion(yaw),
            physicsClientId=client,
        )

    bodies: list[int] = []
    for wall in world.walls:
        half = (0.5 * wall.length, 0.5 * wall.thickness, 0.5 * wall.height)
        cx = 0.5 * (wall.start[0] + wall.end[0])
        cy = 0.5 * (wall.start[1] + wall.end[1])
        bodies.append(place(box_shape(half, WALL_RGBA), cx, cy, half[2], wall.yaw))
    for box in world.boxes:
        half = (0.5 * box.size[0], 0.5 * box.size[1], 0.5 * box.size[2])
        bodies.append(
            place(box_shape(half, BOX_RGBA), box.center[0], box.center[1], half[2], box.yaw)
        )
    for cyl in world.cylinders:
        shape = cylinder_shape(cyl.radius, cyl.height)
        bodies.append(place(shape, cyl.center[0], cyl.center[1], 0.5 * cyl.height, 0.0))
    for poly in world.polygons:
        bodies.append(place(_prism_shape(client, poly), 0.0, 0.0, 0.0, 0.0))
    return tuple(bodies)


def _prism_shape(client: int, poly: Polygon) -> tuple[int, int]:
    """A polygon extruded from z = 0 to its height, as a static triangle mesh.

    A triangle mesh rather than a convex hull: it is exact for concave outlines, and rays hit
    its faces exactly (a hull carries a 1 mm collision margin).
    """
    ring = np.asarray(poly.points, dtype=float)
    if _area(ring) < 0.0:
        ring = ring[::-1]
    n = len(ring)
    h = poly.height
    caps = _triangulate(ring)
    vertices = [(x, y, 0.0) for x, y in ring] + [(x, y, h) for x, y in ring]
    indices: list[int] = []
    for a, b, c in caps:
        indices += [a, c, b, a + n, b + n, c + n]  # bottom faces down, top faces up
    for i in range(n):
        j = (i + 1) % n
        indices += [i, j, j + n, i, j + n, i + n]  # counter-clockwise seen from outside
    collision = p.createCollisionShape(
        p.GEOM_MESH, vertices=vertices, indices=indices, physicsClientId=client
    )
    # Visual: every face gets its own vertices and normal, for flat shading in renders.
    v_vis: list[tuple[float, float, float]] = []
    n_vis: list[tuple[float, float, float]] = []
    i_vis: list[int] = []
    for k in range(0, len(indices), 3):
        tri = [vertices[m] for m in indices[k : k + 3]]
        normal = np.cross(np.subtract(tri[1], tri[0]), np.subtract(tri[2], tri[0]))
        normal = normal / max(float(np.linalg.norm(normal)), 1e-12)
        i_vis += [len(v_vis), len(v_vis) + 1, len(v_vis) + 2]
        v_vis += tri
        n_vis += [(float(normal[0]), float(normal[1]), float(normal[2]))] * 3
    visual = p.createVisualShape(
        p.GEOM_MESH,
        vertices=v_vis,
        indices=i_vis,
        normals=n_vis,
        rgbaColor=POLYGON_RGBA,
        physicsClientId=client,
    )
    return collision, visual


def _area(ring: FloatArray) -> float:
    nxt = np.roll(ring, -1, axis=0)
    return 0.5 * float(np.sum(ring[:, 0] * nxt[:, 1] - nxt[:, 0] * ring[:, 1]))


def _triangulate(ring: FloatArray) -> list[tuple[int, int, int]]:
    """Ear clipping of a simple counter-clockwise polygon into vertex-index triangles."""
    left = list(range(len(ring)))
    triangles: list[tuple[int, int, int]] = []
    while len(left) > 3:
        m = len(left)
        for k in range(m):
            i0, i1, i2 = left[k - 1], left[k], left[(k + 1) % m]
            a, b, c = ring[i0], ring[i1], ring[i2]
            turn = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            if abs(turn) <= 1e-12:
                del left[k]  # a straight-through vertex adds nothing to the outline
                break
            if turn < 0.0:
                continue  # reflex corner: not an ear
            others = ring[[j for j in left if j not in (i0, i1, i2)]]
            if len(others) and _in_triangle(others, a, b, c).any():
                continue
            triangles.append((i0, i1, i2))
            del left[k]
            break
        else:
            raise FctlError("could not triangulate a polygon (is it simple?)")
    triangles.append((left[0], left[1], left[2]))
    return triangles


def _in_triangle(pts: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray) -> np.ndarray:
    def side(p0: FloatArray, p1: FloatArray) -> FloatArray:
        return (p1[0] - p0[0]) * (pts[:, 1] - p0[1]) - (p1[1] - p0[1]) * (pts[:, 0] - p0[0])

    # Points on the triangle's boundary count as inside: such an ear would cut the outline.
    return (side(a, b) >= 0.0) & (side(b, c) >= 0.0) & (side(c, a) >= 0.0)


def _wheel_joints(client: int, body: int, profile: RobotProfile) -> tuple[int, int]:
    where = str(profile.source or profile.urdf)
    names = {}
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        info = p.getJointInfo(body, j, physicsClientId=client)
        names[info[1].decode()] = (j, info[2])
    found = []
    for key in ("left_wheel_joint", "right_wheel_joint"):
        name = getattr(profile, key)
        if name not in names:
            raise ConfigError(
                f"no joint {name!r} in {profile.urdf.name}",
                path=where,
                key=key,
                hint=did_you_mean(name, names),
            )
        index, kind = names[name]
        if kind != p.JOINT_REVOLUTE:  # URDF continuous joints load as revolute ones
            raise ConfigError(f"joint {name!r} is not revolute or continuous", path=where, key=key)
        found.append(index)
    _check_wheels(client, body, found, profile, where)
    return found[0], found[1]


def _check_wheels(
    client: int, body: int, joints: Sequence[int], profile: RobotProfile, where: str
) -> None:
    # The wheel links' frames relative to the base frame: the track width is their distance.
    base_pos, base_orn = _frame_of_base(client, body)
    inv_pos, inv_orn = p.invertTransform(base_pos, base_orn)
    centres = []
    for joint in joints:
        link_pos = p.getLinkState(
            body, joint, computeForwardKinematics=True, physicsClientId=client
        )[4]
        local, _ = p.multiplyTransforms(inv_pos, inv_orn, link_pos, (0.0, 0.0, 0.0, 1.0))
        centres.append(np.asarray(local))
        shapes = p.getCollisionShapeData(body, joint, physicsClientId=client)
        cylinders = [s for s in shapes if s[2] == p.GEOM_CYLINDER]
        if cylinders:
            radius = cylinders[0][3][1]
            if abs(radius - profile.wheel_radius) > GEOMETRY_TOLERANCE * profile.wheel_radius:
                raise ConfigError(
                    f"is {profile.wheel_radius} but the URDF's wheel has radius {radius:.4f}",
                    path=where,
                    key="wheel_radius",
                )
    track = float(np.linalg.norm(centres[0] - centres[1]))
    if abs(track - profile.track_width) > GEOMETRY_TOLERANCE * profile.track_width:
        raise ConfigError(
            f"is {profile.track_width} but the URDF's wheels are {track:.4f} apart",
            path=where,
            key="track_width",
        )
    if centres[0][1] < centres[1][1]:
        raise ConfigError(
            "names the wheel on the right-hand side (-y) of the robot",
            path=where,
            key="left_wheel_joint",
        )


def _frame_of_base(client: int, body: int) -> tuple[Sequence[float], Sequence[float]]:
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    info = p.getDynamicsInfo(body, -1, physicsClientId=client)
    inv_pos, inv_orn = p.invertTransform(info[3], info[4])
    return p.multiplyTransforms(pos, orn, inv_pos, inv_orn)


def _prepare_wheeled(client: int, body: int, left: int, right: int) -> None:
    # PyBullet damps every body by default (0.04); an ideal unicycle has no such drag.
    for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
        p.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
    # Revolute joints come with velocity motors holding them still; start free-rolling.
    p.setJointMotorControlArray(
        body,
        [left, right],
        p.VELOCITY_CONTROL,
        targetVelocities=[0.0, 0.0],
        forces=[0.0, 0.0],
        physicsClientId=client,
    )


# ---- small numeric helpers ----


def _poses(poses: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(poses, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ParameterError(name, f"must have shape (N, 3) of (x, y, theta), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ParameterError(name, "contains NaN or infinite values")
    return arr


def _vector(values: ArrayLike, n: int, name: str) -> FloatArray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ParameterError(name, f"must hold one value per robot ({n}), got shape {arr.shape}")
    if not _all_finite(arr):  # every physics tick: a small team's in Python floats
        raise ParameterError(name, "contains NaN or infinite values")
    return arr


def _yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def _conjugate(q: FloatArray) -> FloatArray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def _multiply(q: FloatArray, r: FloatArray) -> FloatArray:
    """Hamilton products of (x, y, z, w) quaternions, row by row."""
    x1, y1, z1, w1 = q.T
    x2, y2, z2, w2 = r.T
    return np.column_stack(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ]
    )


# Column orders of the cross product a x b: component i is a[i+1] b[i+2] - a[i+2] b[i+1].
_NEXT = np.array([1, 2, 0])
_AFTER = np.array([2, 0, 1])


@lru_cache(maxsize=16)
def _inertial_constants(
    com_orientation: tuple[float, float, float, float], com_offset: tuple[float, float, float]
) -> tuple[tuple[FloatArray, ...], FloatArray]:
    """What read_poses multiplies by, made once per inertial frame (robot kind), not per tick:
    the factors of ``_multiply_constant`` for the inverse inertial rotation, and the offset."""
    x2, y2, z2, w2 = (float(c) for c in _conjugate(np.asarray(com_orientation, dtype=float)))
    factors = (
        np.array([x2, y2, z2, w2]),
        np.array([w2, -z2, y2, -x2]),
        np.array([z2, w2, -x2, -y2]),
        np.array([-y2, x2, w2, -z2]),
    )
    return factors, np.asarray(com_offset, dtype=float)


@lru_cache(maxsize=16)
def _inertial_scalars(
    com_orientation: tuple[float, float, float, float], com_offset: tuple[float, float, float]
) -> tuple[tuple[tuple[float, float, float, float], ...], tuple[float, float, float]]:
    """``_inertial_constants`` as Python floats, for ``_base_poses_scalar``."""
    factors, offset = _inertial_constants(com_orientation, com_offset)
    rows = tuple((float(f[0]), float(f[1]), float(f[2]), float(f[3])) for f in factors)
    return rows, (float(offset[0]), float(offset[1]), float(offset[2]))


def _base_poses_scalar(
    states: list[tuple[tuple[float, ...], tuple[float, ...]]],
    factors: tuple[tuple[float, float, float, float], ...],
    offset: tuple[float, float, float],
) -> FloatArray:
    """read_poses's maths for a small team in Python floats: each array operation there costs
    ~1.5 us whatever its size, some twenty of them a tick, while a robot's maths here is ~40
    float operations. Each value is the same IEEE products and sums, in the same order, as
    ``_multiply_constant`` and ``_rotate_constant`` (Python's float arithmetic is numpy's
    float64 arithmetic), so the poses are bit for bit the array path's
    (tests/sim/test_build.py); the heading's arctan2 stays numpy's (fctl.fast explains why)."""
    (wx, wy, wz, ww), (xx, xy, xz, xw), (yx, yy, yz, yw), (zx, zy, zz, zw) = factors
    vx, vy, vz = offset
    xs: list[float] = []
    ys: list[float] = []
    sin_part: list[float] = []
    cos_part: list[float] = []
    for (px, py, _), (qx, qy, qz, qw) in states:
        # _multiply_constant: q_w by_w + q_x by_x + q_y by_y + q_z by_z, component by component
        x = qw * wx + qx * xx + qy * yx + qz * zx
        y = qw * wy + qx * xy + qy * yy + qz * zy
        z = qw * wz + qx * xz + qy * yz + qz * zz
        w = qw * ww + qx * xw + qy * yw + qz * zw
        # _rotate_constant: t = 2 (u_next v_after - u_after v_next); v + w t + (u_next t_after - u_after t_next)
        tx = 2.0 * (y * vz - z * vy)
        ty = 2.0 * (z * vx - x * vz)
        tz = 2.0 * (x * vy - y * vx)
        xs.append(px - (vx + w * tx + (y * tz - z * ty)))
        ys.append(py - (vy + w * ty + (z * tx - x * tz)))
        sin_part.append(2.0 * (w * z + x * y))
        cos_part.append(1.0 - 2.0 * (y * y + z * z))
    out = np.empty((len(xs), 3))
    out[:, 0] = xs
    out[:, 1] = ys
    out[:, 2] = np.arctan2(sin_part, cos_part)
    return out


def _multiply_constant(q: FloatArray, factors: tuple[FloatArray, ...]) -> FloatArray:
    """``_multiply(q, r)`` for one quaternion r given as its ``_inertial_constants`` factors,
    column-wise: every element is the same four products summed in the same order as there
    (a - b is a + (-b), and x (-y) is -(x y), exactly in floating point)."""
    by_w, by_x, by_y, by_z = factors
    return q[:, 3:4] * by_w + q[:, 0:1] * by_x + q[:, 1:2] * by_y + q[:, 2:3] * by_z


def _rotate_constant(q: FloatArray, v: FloatArray) -> FloatArray:
    """``_rotate(q, v)`` for one vector v (3,), with the same operations element by element."""
    u = q[:, :3]
    w = q[:, 3:4]
    u_next = u[:, _NEXT]
    u_after = u[:, _AFTER]
    t = 2.0 * (u_next * v[_AFTER] - u_after * v[_NEXT])
    return v + w * t + (u_next * t[:, _AFTER] - u_after * t[:, _NEXT])


def _rotate(q: FloatArray, v: FloatArray) -> FloatArray:
    """Vectors v (N, 3) rotated by unit quaternions q (N, 4)."""
    u = q[:, :3]
    w = q[:, 3:4]
    t = 2.0 * _cross(u, v)
    return v + w * t + _cross(u, t)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    # np.cross costs ~50 us per call in axis bookkeeping; this runs every control tick.
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out
