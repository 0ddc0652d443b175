"""fctl.sim.build: scenes in PyBullet, the wheeled robot against the unicycle, kinematic poses, rays."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from fctl.errors import ConfigError, ParameterError
from fctl.scenario.robot import RobotProfile, load_profile
from fctl.scenario.spec import Timing
from fctl.scenario.world import World, load_world
from fctl.sim import build
from fctl.sim.build import (
    BuiltScene,
    PoseWriter,
    build_scene,
    connect,
    drive,
    read_poses,
    write_poses,
)

ROOT = Path(__file__).resolve().parents[2]
# The engine's default physics: what every mission without a `rates physics=` runs at.
DT = 1.0 / Timing.physics_rate
ITERATIONS = Timing.solver_iterations
# The ray plane of robots/diffdrive.yaml: above the wheels, through the chassis box.
RAY_Z = 0.08


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile(ROOT / "robots" / "diffdrive.yaml")


# Both shipped robot types (robots/diffdrive.yaml and the lighter robots/small.yaml) must move
# like the unicycle and show rays the same body in both modes: a mixed team relies on it.
@pytest.fixture(scope="module", params=["diffdrive", "small"])
def each_profile(request: pytest.FixtureRequest) -> RobotProfile:
    return load_profile(ROOT / "robots" / f"{request.param}.yaml")


@pytest.fixture
def client() -> Iterator[int]:
    cid = connect(DT, ITERATIONS)
    yield cid
    p.disconnect(physicsClientId=cid)


def _ray(client: int, start: tuple[float, float], end: tuple[float, float]) -> tuple[int, float]:
    """The body a horizontal ray at RAY_Z hits first and the distance to the hit."""
    hit = p.rayTestBatch([(*start, RAY_Z)], [(*end, RAY_Z)], physicsClientId=client)[0]
    return hit[0], hit[2] * math.dist(start, end)


def _unicycle_step(q: np.ndarray, v: float, omega: float, dt: float) -> np.ndarray:
    """Exact unicycle motion over dt under constant (v, omega)."""
    x, y, th = q
    if abs(omega) < 1e-12:
        return np.array([x + v * dt * math.cos(th), y + v * dt * math.sin(th), th])
    return np.array(
        [
            x + v / omega * (math.sin(th + omega * dt) - math.sin(th)),
            y - v / omega * (math.cos(th + omega * dt) - math.cos(th)),
            th + omega * dt,
        ]
    )


def _track(
    client: int, profile: RobotProfile, v: float, omega: float, seconds: float, ramp: bool
) -> tuple[float, float]:
    """Drive one physics robot with wheel speeds for (v, omega); the largest position and
    heading errors against the ideal unicycle given the same commands."""
    start = np.array([0.5, -0.3, 0.7])
    scene = build_scene(client, World(name="flat"), profile, start[None], kinematic=False)
    ideal = start.copy()
    v_cmd = omega_cmd = 0.0
    worst_pos = worst_heading = 0.0
    for _ in range(round(seconds / DT)):
        if ramp:  # what fctl.controllers.saturate delivers: changes limited by accel_max, alpha_max
            v_cmd += float(np.clip(v - v_cmd, -profile.accel_max * DT, profile.accel_max * DT))
            omega_cmd += float(
                np.clip(omega - omega_cmd, -profile.alpha_max * DT, profile.alpha_max * DT)
            )
        else:
            v_cmd, omega_cmd = v, omega
        drive(
            scene, *profile.wheel_speeds([v_cmd], [omega_cmd]), max_force=profile.wheel_torque_max
        )
        p.stepSimulation(physicsClientId=client)
        ideal = _unicycle_step(ideal, v_cmd, omega_cmd, DT)
        pose = read_poses(scene)[0]
        worst_pos = max(worst_pos, math.dist(pose[:2], ideal[:2]))
        worst_heading = max(
            worst_heading, abs((pose[2] - ideal[2] + math.pi) % (2 * math.pi) - math.pi)
        )
    return worst_pos, worst_heading


# ---- the physics robot moves like the unicycle ----
# Measured (pybullet 3.2.7, 120 Hz, 20 solver iterations, the defaults since issue 12): step
# commands (0.2, 0) 10.2 mm / 0.00004 rad, (0.1, 0.3) 6.1 mm / 0.015 rad, nearly all of it the
# first 0.1 s, while the torque-limited wheels catch up with a command that jumps from rest;
# accel-limited commands within 3.3 mm / 0.00002 rad, the position error largest in turns and
# growing with the physics step (the tight turn (0.4, 2.0): 1.6 mm at 240 Hz, 3.3 mm at 120 Hz,
# 5.0 mm at 80 Hz; the right arc 1.2 / 2.3 mm at 240 / 120 Hz); 30 s (6 m)
# straight 0.32 mm / 0.00009 rad. Before issue 12 (240 Hz, 10 iterations) that run drifted
# 2.3 mm / 0.0007 rad, the bound physics must stay within (test below); 120 Hz with only 10
# iterations drifts 15 mm / 0.005 rad.
# robots/small.yaml (lighter, smaller wheels; measured at 240 Hz / 10 iterations): 30 s straight
# 5.0 mm / 0.0013 rad, the tight accel-limited turn 0.0014 rad (robots/small.urdf says how its
# wheel inertia was chosen).


@pytest.mark.parametrize(("v", "omega"), [(0.2, 0.0), (0.1, 0.3)], ids=["straight", "arc"])
def test_step_commands_track_the_unicycle(
    client: int, each_profile: RobotProfile, v: float, omega: float
) -> None:
    pos, heading = _track(client, each_profile, v, omega, 5.0, ramp=False)
    assert pos < 0.02 and heading < 0.025


@pytest.mark.parametrize(
    ("v", "omega"),
    [(0.2, 0.0), (0.1, 0.3), (0.0, 1.0), (0.3, -0.5), (0.5, 0.0), (0.4, 2.0)],
    ids=["straight", "arc", "spin", "right-arc", "full-speed", "tight"],
)
def test_accel_limited_commands_track_the_unicycle(
    client: int, each_profile: RobotProfile, v: float, omega: float
) -> None:
    pos, heading = _track(client, each_profile, v, omega, 5.0, ramp=True)
    assert pos < 0.005 and heading < 0.002


def test_a_long_straight_run_does_not_drift(client: int, each_profile: RobotProfile) -> None:
    # At the defaults: diffdrive 0.31 mm / 0.00009 rad, small 0.25 mm / 0.000006 rad.
    pos, heading = _track(client, each_profile, 0.2, 0.0, 30.0, ramp=True)
    assert pos < 0.0023 and heading < 0.0007


def test_physics_robots_start_at_rest_where_placed(client: int, profile: RobotProfile) -> None:
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 2.0], [-1.0, 2.0, -3.0]])
    scene = build_scene(client, World(name="flat"), profile, poses, kinematic=False)
    np.testing.assert_allclose(read_poses(scene), poses, atol=1e-12)
    for _ in range(240):  # motors off: nothing should move or sink
        p.stepSimulation(physicsClientId=client)
    np.testing.assert_allclose(read_poses(scene), poses, atol=1e-4)
    base = p.getLinkState(scene.robots[0], scene.left_joint, physicsClientId=client)[4]
    assert base[2] == pytest.approx(profile.wheel_radius, abs=1e-3)


def test_wheels_grip_and_the_caster_slides(client: int, profile: RobotProfile) -> None:
    scene = build_scene(client, World(name="flat"), profile, np.zeros((1, 3)), kinematic=False)
    body = scene.robots[0]
    friction = {
        p.getJointInfo(body, j, physicsClientId=client)[12].decode(): p.getDynamicsInfo(
            body, j, physicsClientId=client
        )[1]
        for j in range(p.getNumJoints(body, physicsClientId=client))
    }
    assert friction == {"left_wheel": 1.0, "right_wheel": 1.0, "caster": 0.0}


def test_runs_are_deterministic(profile: RobotProfile) -> None:
    results = []
    for _ in range(2):
        cid = connect(DT, ITERATIONS)
        scene = build_scene(
            cid,
            load_world(ROOT / "worlds" / "wall.yaml"),
            profile,
            np.array([[0, 0, 0], [0, -0.8, 0]]),
            False,
        )
        for k in range(480):
            drive(scene, [2.0 + k * 0.01, 3.0], [3.0, 2.0 + k * 0.01], 0.1)
            p.stepSimulation(physicsClientId=cid)
        results.append(read_poses(scene))
        p.disconnect(physicsClientId=cid)
    assert np.array_equal(results[0], results[1])


def _reference_read_poses(scene: BuiltScene) -> np.ndarray:
    """read_poses as it was before issue 12: rows filled one by one, then the row-wise
    quaternion maths of fctl.sim.build. The fast path must give these poses bit for bit."""
    from fctl.sim.build import _conjugate, _multiply, _rotate

    n = len(scene.robots)
    pos = np.empty((n, 3))
    quat = np.empty((n, 4))
    for i, body in enumerate(scene.robots):
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=scene.client)
        pos[i] = position
        quat[i] = orientation
    inv_q = _conjugate(np.asarray(scene.com_orientation, dtype=float))
    frame_q = _multiply(quat, np.broadcast_to(inv_q, quat.shape))
    frame_pos = pos - _rotate(frame_q, np.broadcast_to(np.asarray(scene.com_offset), pos.shape))
    x, y, z, w = frame_q.T
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.column_stack([frame_pos[:, 0], frame_pos[:, 1], yaw])


def test_read_poses_is_bit_identical_to_the_row_by_row_maths(
    client: int, profile: RobotProfile
) -> None:
    rng = np.random.default_rng(12)
    poses = np.column_stack(
        [rng.uniform(-3, 3, 40), rng.uniform(-3, 3, 40), rng.uniform(-4, 4, 40)]
    )
    poses[:4, 2] = [0.0, math.pi, -math.pi, 0.5 * math.pi]  # exact axis-aligned headings
    scene = build_scene(client, World(name="flat"), profile, poses, kinematic=False)
    assert np.array_equal(read_poses(scene), _reference_read_poses(scene))
    for _ in range(60):  # moving, pitching and rolling robots, contacts between some of them
        drive(scene, rng.uniform(-16, 16, 40), rng.uniform(-16, 16, 40), 0.1)
        p.stepSimulation(physicsClientId=client)
    for body in scene.robots[20:]:  # and arbitrary orientations
        q = rng.normal(size=4)
        p.resetBasePositionAndOrientation(
            body,
            rng.uniform(-3, 3, 3).tolist(),
            (q / np.linalg.norm(q)).tolist(),
            physicsClientId=client,
        )
    assert np.array_equal(read_poses(scene), _reference_read_poses(scene))
    for _ in range(5):  # any inertial frame, not only the diffdrive's
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        offset = tuple(float(c) for c in rng.normal(scale=0.05, size=3))
        other = dataclasses.replace(
            scene,
            com_offset=offset,
            com_orientation=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
        )
        assert np.array_equal(read_poses(other), _reference_read_poses(other))


@pytest.mark.parametrize("team", [1, 4, 32])
def test_small_teams_read_their_poses_bit_for_bit_as_the_array_path(
    client: int, profile: RobotProfile, team: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Teams up to SCALAR_POSES_MAX take the Python-float path: it must be the array path's
    # poses exactly, for any orientation and inertial frame.
    assert team <= build.SCALAR_POSES_MAX
    rng = np.random.default_rng(31 + team)
    poses = np.column_stack(
        [rng.uniform(-3, 3, team), rng.uniform(-3, 3, team), rng.uniform(-4, 4, team)]
    )
    poses[: min(team, 4), 2] = [0.0, math.pi, -math.pi, 0.5 * math.pi][: min(team, 4)]
    scene = build_scene(client, World(name="flat"), profile, poses, kinematic=False)
    for _ in range(30):
        drive(scene, rng.uniform(-16, 16, team), rng.uniform(-16, 16, team), 0.1)
        p.stepSimulation(physicsClientId=client)
    for body in scene.robots[team // 2 :]:
        q = rng.normal(size=4)
        p.resetBasePositionAndOrientation(
            body, rng.uniform(-3, 3, 3).tolist(), (q / np.linalg.norm(q)).tolist(), physicsClientId=client
        )
    frames = [scene]
    for _ in range(4):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        offset = tuple(float(c) for c in rng.normal(scale=0.05, size=3))
        frames.append(
            dataclasses.replace(
                scene, com_offset=offset, com_orientation=(float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            )
        )
    scalar = [read_poses(s) for s in frames]
    monkeypatch.setattr(build, "SCALAR_POSES_MAX", 0)
    for s, got in zip(frames, scalar, strict=True):
        assert got.shape == (team, 3) and got.dtype == np.float64 and got.flags.c_contiguous
        assert np.array_equal(got, read_poses(s))
        assert np.array_equal(got, _reference_read_poses(s))


def test_drive_validates_its_inputs(client: int, profile: RobotProfile) -> None:
    scene = build_scene(client, World(name="flat"), profile, np.zeros((2, 3)), kinematic=False)
    with pytest.raises(ParameterError, match="one value per robot"):
        drive(scene, [1.0], [1.0, 1.0], 0.1)
    with pytest.raises(ParameterError, match="NaN"):
        drive(scene, [1.0, float("nan")], [1.0, 1.0], 0.1)
    with pytest.raises(ParameterError, match="max_force"):
        drive(scene, [1.0, 1.0], [1.0, 1.0], 0.0)


def test_a_profile_that_disagrees_with_its_urdf_is_refused(
    client: int, profile: RobotProfile
) -> None:
    flat = World(name="flat")
    cases = [
        (dataclasses.replace(profile, wheel_radius=0.05), "wheel_radius"),
        (dataclasses.replace(profile, track_width=0.2), "track_width"),
        (dataclasses.replace(profile, left_wheel_joint="left_wheel_jnt"), "left_wheel_joint"),
        (
            dataclasses.replace(
                profile, left_wheel_joint="right_wheel_joint", right_wheel_joint="left_wheel_joint"
            ),
            "left_wheel_joint",
        ),
        (dataclasses.replace(profile, left_wheel_joint="caster_joint"), "left_wheel_joint"),
    ]
    for wrong, key in cases:
        with pytest.raises(ConfigError) as caught:
            build_scene(client, flat, wrong, np.zeros((1, 3)), kinematic=False)
        assert caught.value.key == key, wrong
    with pytest.raises(ConfigError) as caught:
        build_scene(
            client,
            flat,
            dataclasses.replace(profile, left_wheel_joint="left_wheel_jnt"),
            np.zeros((1, 3)),
            False,
        )
    assert caught.value.hint == "did you mean left_wheel_joint?"


# ---- kinematic robots ----


def test_kinematic_poses_round_trip(client: int, profile: RobotProfile) -> None:
    rng = np.random.default_rng(3)
    scene = build_scene(client, World(name="flat"), profile, np.zeros((16, 3)), kinematic=True)
    assert scene.kinematic and scene.left_joint == scene.right_joint == -1
    poses = np.column_stack([rng.uniform(-5, 5, (16, 2)), rng.uniform(-math.pi, math.pi, 16)])
    write_poses(scene, poses)
    np.testing.assert_allclose(read_poses(scene), poses, atol=1e-12)
    z = [p.getBasePositionAndOrientation(b, physicsClientId=client)[0][2] for b in scene.robots]
    np.testing.assert_allclose(z, profile.wheel_radius)
    for _ in range(60):  # fixed bodies: physics steps leave them where they were put
        p.stepSimulation(physicsClientId=client)
    np.testing.assert_allclose(read_poses(scene), poses, atol=1e-12)
    with pytest.raises(ParameterError, match="kinematic"):
        drive(scene, np.zeros(16), np.zeros(16), 0.1)
    with pytest.raises(ParameterError, match="rows"):
        write_poses(scene, poses[:3])


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_the_pose_writer_writes_what_write_poses_writes(client: int, profile: RobotProfile, kernel: str) -> None:
    """Bit for bit the same PyBullet poses, and write_poses's errors for poses it cannot take."""
    from fctl import fast

    if kernel == "numba":
        pytest.importorskip("numba")
    rng = np.random.default_rng(5)
    scene = build_scene(client, World(name="flat"), profile, np.zeros((5, 3)), kinematic=True)
    writer = PoseWriter(scene)
    state = lambda: [p.getBasePositionAndOrientation(b, physicsClientId=client) for b in scene.robots]  # noqa: E731
    with fast.using(kernel):
        for _ in range(3):
            poses = np.column_stack([rng.uniform(-5, 5, (5, 2)), rng.uniform(-7, 7, 5)])
            write_poses(scene, poses)
            want = state()
            write_poses(scene, np.zeros((5, 3)))
            writer(poses)
            assert state() == want
        bad = poses.copy()
        bad[3, 2] = np.nan
        with pytest.raises(ParameterError, match="NaN"):
            writer(bad)
        with pytest.raises(ParameterError, match="rows"):
            writer(poses[:3])


def test_rays_hit_the_kinematic_box_where_it_was_moved(client: int, profile: RobotProfile) -> None:
    scene = build_scene(client, World(name="flat"), profile, np.zeros((1, 3)), kinematic=True)
    write_poses(scene, [[5.0, 5.0, 0.0]])
    body, distance = _ray(client, (3.0, 5.0), (7.0, 5.0))
    assert body == scene.robots[0] and distance == pytest.approx(2.0 - 0.09, abs=1e-6)
    write_poses(scene, [[5.0, 5.0, math.pi / 4]])  # corner first: half a diagonal from the centre
    body, distance = _ray(client, (3.0, 5.0), (7.0, 5.0))
    # Bullet rounds box corners by its collision margin: 0.4 mm here
    assert body == scene.robots[0] and distance == pytest.approx(
        2.0 - 0.09 * math.sqrt(2), abs=1e-3
    )
    assert _ray(client, (3.0, 0.0), (7.0, 0.0))[0] == -1  # nothing left at the old place


def test_rays_see_the_same_box_on_both_robots(each_profile: RobotProfile) -> None:
    distances = []
    for kinematic in (False, True):
        cid = connect(DT, ITERATIONS)
        build_scene(cid, World(name="flat"), each_profile, np.array([[0.0, 0.0, 0.3]]), kinematic)
        # from the front, the side and behind (over the caster)
        distances.append(
            [
                _ray(cid, (math.cos(a) * 2, math.sin(a) * 2), (0.0, 0.0))[1]
                for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)
            ]
        )
        p.disconnect(physicsClientId=cid)
    np.testing.assert_allclose(distances[0], distances[1], atol=1e-6)


# ---- worlds in PyBullet ----


def test_obstacles_are_where_the_world_says(client: int, profile: RobotProfile) -> None:
    world = World.from_dict(
        {
            "name": "shapes",
            "walls": [{"start": [0, 3], "end": [4, 3], "thickness": 0.2}],
            "boxes": [{"center": [10, 0], "size": [2, 1, 1], "yaw": "90 deg"}],
            "cylinders": [{"center": [20, 0], "radius": 1}],
            "polygons": [
                {"points": [[30, 0], [31, 0], [31, 1], [32, 1], [32, 0], [33, 0], [33, 2], [30, 2]]}
            ],
        }
    )
    scene = build_scene(client, world, profile, np.zeros((0, 3)), kinematic=True)
    assert len(scene.obstacles) == 4 and scene.ground is not None and scene.robots == ()
    wall, box, cylinder, polygon = scene.obstacles
    assert _ray(client, (2.0, 5.0), (2.0, 0.0)) == (wall, pytest.approx(1.9, abs=1e-6))
    assert _ray(client, (10.0, 3.0), (10.0, 0.0)) == (box, pytest.approx(2.0, abs=1e-6))
    assert _ray(client, (23.0, 0.0), (20.0, 0.0)) == (cylinder, pytest.approx(2.0, abs=1e-3))
    assert _ray(client, (31.5, -1.0), (31.5, 3.0)) == (
        polygon,
        pytest.approx(2.0, abs=1e-6),
    )  # the notch is open
    assert _ray(client, (29.0, 0.5), (34.0, 0.5)) == (polygon, pytest.approx(1.0, abs=1e-6))
    assert _ray(client, (29.0, 2.5), (34.0, 2.5))[0] == -1  # nothing above the polygon's top edge
    # a ray above the obstacles' 0.5 m height passes
    assert p.rayTestBatch([(2.0, 5.0, 0.6)], [(2.0, 0.0, 0.6)], physicsClientId=client)[0][0] == -1


@pytest.mark.parametrize("name", ["empty", "wall", "passage", "cluttered"])
def test_shipped_worlds_build_with_their_start_poses(name: str, profile: RobotProfile) -> None:
    world = load_world(ROOT / "worlds" / f"{name}.yaml")
    poses = np.array([world.starts[f"R{i}"] for i in range(1, 5)])
    for kinematic in (True, False):
        cid = connect(DT, ITERATIONS)
        scene = build_scene(cid, world, profile, poses, kinematic)
        assert len(scene.obstacles) == world.obstacle_count and len(scene.robots) == 4
        for body in scene.robots:  # nobody starts touching an obstacle
            for obstacle in scene.obstacles:
                assert not p.getClosestPoints(body, obstacle, 0.0, physicsClientId=cid)
        p.disconnect(physicsClientId=cid)


def test_connect_validates_and_configures() -> None:
    with pytest.raises(ParameterError):
        connect(0.0, 10)
    with pytest.raises(ParameterError):
        connect(DT, 0)
    cid = connect(0.005, 7)
    params = p.getPhysicsEngineParameters(physicsClientId=cid)
    assert params["fixedTimeStep"] == 0.005 and params["numSolverIterations"] == 7
    assert params["gravityAccelerationZ"] == pytest.approx(-9.81)
    p.disconnect(physicsClientId=cid)


def test_build_scene_validates_poses(client: int, profile: RobotProfile) -> None:
    with pytest.raises(ParameterError, match=r"\(N, 3\)"):
        build_scene(client, World(name="flat"), profile, np.zeros((2, 2)), kinematic=True)
    with pytest.raises(ParameterError, match="NaN"):
        build_scene(client, World(name="flat"), profile, [[0.0, float("nan"), 0.0]], kinematic=True)


def test_an_unloadable_urdf_is_a_config_error(
    client: int, profile: RobotProfile, tmp_path: Path
) -> None:
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>\n")
    with pytest.raises(ConfigError, match="could not load the URDF") as caught:
        build_scene(
            client,
            World(name="flat"),
            dataclasses.replace(profile, urdf=broken),
            np.zeros((1, 3)),
            False,
        )
    assert caught.value.path == str(broken)


def test_a_world_without_ground_has_none(client: int, profile: RobotProfile) -> None:
    scene: BuiltScene = build_scene(
        client, World(name="space", ground=False), profile, np.zeros((1, 3)), kinematic=True
    )
    assert scene.ground is None


# ---- a mixed team: each robot of its own profile ----


def test_a_mixed_team_is_built_and_driven_with_each_robots_own_body(client: int) -> None:
    big = load_profile(ROOT / "robots" / "diffdrive.yaml")
    small = load_profile(ROOT / "robots" / "small.yaml")
    profiles = [big, small, small, big]
    start = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.0, 2.0, -0.5], [0.0, 3.0, 1.0]])
    scene = build_scene(client, World(name="flat"), big, start, kinematic=False, profiles=profiles)
    names = [p.getBodyInfo(b, physicsClientId=client)[1].decode() for b in scene.robots]
    assert names == ["fctl_diffdrive", "fctl_small", "fctl_small", "fctl_diffdrive"]
    for _ in range(10):  # each rests on its own wheels, where it was placed
        p.stepSimulation(physicsClientId=client)
    np.testing.assert_allclose(read_poses(scene), start, atol=1e-3)
    # Both URDFs number their wheel joints alike; the wheels' axles stand at their own radius.
    heights = [p.getLinkState(b, scene.left_joint, physicsClientId=client)[4][2] for b in scene.robots]
    np.testing.assert_allclose(heights, [q.wheel_radius for q in profiles], atol=1e-3)
    # Each robot's wheels turned for (v, omega) with its own radius and track: all drive alike.
    v, omega = 0.2, 0.4
    r = np.array([q.wheel_radius for q in profiles])
    half = 0.5 * np.array([q.track_width for q in profiles]) * omega
    torque = np.array([q.wheel_torque_max for q in profiles])
    for _ in range(round(2.0 / DT)):
        drive(scene, (v - half) / r, (v + half) / r, max_force=torque)
        p.stepSimulation(physicsClientId=client)
    moved = read_poses(scene) - start
    np.testing.assert_allclose(moved[:, 2], moved[0, 2], atol=0.02)
    assert abs(moved[0, 2] - 2.0 * omega) < 0.05 and np.all(np.hypot(moved[:, 0], moved[:, 1]) > 0.3)


def test_a_mixed_kinematic_team_stands_each_robot_at_its_own_height(client: int) -> None:
    big = load_profile(ROOT / "robots" / "diffdrive.yaml")
    small = load_profile(ROOT / "robots" / "small.yaml")
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.3]])
    scene = build_scene(client, World(name="flat"), big, poses, kinematic=True, profiles=[big, small])
    poses = poses + [0.5, 0.5, 0.0]
    write_poses(scene, poses)
    np.testing.assert_allclose(read_poses(scene), poses, atol=1e-9)
    z = [p.getBasePositionAndOrientation(b, physicsClientId=client)[0][2] for b in scene.robots]
    np.testing.assert_allclose(z, [big.wheel_radius, small.wheel_radius])
    # The rays see each robot's own box, 0.18 m and 0.12 m square: from behind robot 1, and
    # from below through robot 2's centre (turned by 0.3 rad, its face 0.06 / cos(0.3) away).
    assert _ray(client, (-1.0, 0.5), (0.5, 0.5)) == (scene.robots[0], pytest.approx(1.5 - 0.09, abs=1e-6))
    hit = _ray(client, (1.5, -1.0), (1.5, 0.5))
    assert hit == (scene.robots[1], pytest.approx(1.5 - 0.06 / math.cos(0.3), abs=1e-6))


def test_a_team_of_one_body_builds_the_scene_of_one_profile(client: int, profile: RobotProfile) -> None:
    # A team whose profiles differ only in limits shares one body: no per-robot fields.
    ideal = load_profile(ROOT / "robots" / "ideal.yaml")
    scene = build_scene(
        client, World(name="flat"), profile, np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], False,
        profiles=[profile, ideal],
    )
    assert scene.base_z_each is None and scene.wheel_joints_each is None
    with pytest.raises(ParameterError, match="profiles"):
        build_scene(client, World(name="flat"), profile, np.zeros((2, 3)), False, profiles=[profile])
