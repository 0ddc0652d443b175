"""Each compiled twin (fctl.fast.numba_twins) against the numpy function it reproduces, bit for bit.

Inputs are drawn from fixed seeds (deterministic), with the awkward values mixed in where the
original can meet them: signed zeros, values on the limits, NaN and infinities for the
functions that clean non-finite commands, angles far outside (-pi, pi].
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from fctl import fast  # noqa: E402
from fctl.controllers import blend_weights, saturate  # noqa: E402
from fctl.engine.laws import _mix  # noqa: E402
from fctl.engine.safety import SafetyMonitor, close_pairs, outside_bounds  # noqa: E402
from fctl.geometry import relative_state, wrap  # noqa: E402
from fctl.sensing.contour import CORNER, GAP, contour_alpha, fan_angles  # noqa: E402
from fctl.sensing.neighbour import sight_lines  # noqa: E402
from fctl.sim.dynamics import integrate_unicycle  # noqa: E402

# The twins in the form this process loads (jitted, or built ahead of time under FCTL_TWINS=ahead:
# tests/fast/test_ahead.py runs this file so).
tw = fast.load()
if tw is None:
    pytest.skip(fast.UNAVAILABLE, allow_module_level=True)

SEEDS = range(6)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit: NaN equals NaN, +0.0 differs from -0.0."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype == np.float64:
        return bool(np.array_equal(a.view(np.int64), b.view(np.int64)))
    return bool(np.array_equal(a, b))


def awkward(rng: np.random.Generator, n: int, scale: float = 3.0) -> np.ndarray:
    """Normal values with signed zeros and exact halves and wholes mixed in."""
    x = rng.normal(0.0, scale, n)
    pick = rng.integers(0, 6, n)
    x = np.where(pick == 0, 0.0, x)
    x = np.where(pick == 1, -0.0, x)
    x = np.where(pick == 2, np.round(x * 2) / 2, x)
    return x


@pytest.fixture(autouse=True)
def _numpy_path():
    # The originals are called with the twins off, so they run their own numpy code.
    with fast.using("numpy"):
        yield


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.filterwarnings("ignore:invalid value encountered in remainder")
def test_wrap(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = np.concatenate([awkward(rng, 200, 20.0), [np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 2 * np.pi, 1e6, -1e-300, np.nan, np.inf]])
    assert same_bits(tw.wrap(a), wrap(a))


@pytest.mark.parametrize("seed", SEEDS)
def test_relative_state(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 10.0)])
    poses[1] = poses[0]  # a robot on top of its target: d = 0, arctan2(0, 0)
    targets = rng.integers(-1, n, n).astype(np.int64)
    targets[1] = 0
    dx, dy, d, gamma = tw.relative_first(poses, targets)
    beta = tw.relative_bearing(np.arctan2(dy, dx), poses, targets)
    for got, want in zip((d, beta, gamma), relative_state(poses, targets), strict=True):
        assert same_bits(got, want)
    with fast.using("numba"):  # and relative_state itself, dispatching to them
        for got, want in zip(relative_state(poses, targets), (d, beta, gamma), strict=True):
            assert same_bits(got, want)


@pytest.mark.parametrize("seed", SEEDS)
def test_saturate(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 64
    v = awkward(rng, n, 0.6)
    omega = awkward(rng, n, 5.0)
    v[:4] = [np.nan, np.inf, -np.inf, 0.5]  # non-finite commands become 0; one on the limit
    omega[4:7] = [np.nan, -np.inf, 4.0]
    v_prev = awkward(rng, n, 0.4)
    w_prev = awkward(rng, n, 3.0)
    limits = dict(v_max=0.5, omega_max=4.0, wheel_max=16.0, wheel_radius=0.035, track_width=0.15, accel_max=1.0, alpha_max=6.0)
    per_robot = {k: np.abs(rng.normal(x, 0.2 * x, n)) for k, x in limits.items()}
    for lim in (limits, per_robot):
        want = saturate(v, omega, v_prev, w_prev, 0.05, *lim.values())
        arrays = [np.broadcast_to(np.asarray(x, dtype=float), (n,)).copy() for x in lim.values()]
        got = tw.saturate(v, omega, v_prev, w_prev, 0.05, *arrays)
        assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])
        rows = tw.saturate_rows(v, omega, v_prev, w_prev, 0.05, np.array(arrays))  # diffdrive's call
        assert same_bits(rows[0], want[0]) and same_bits(rows[1], want[1])
    # No limit reached anywhere: the numpy path skips its scaling; the twin must agree.
    calm = (0.1 * np.tanh(v), 0.5 * np.tanh(omega))
    want = saturate(*calm, calm[0], calm[1], 0.05, *limits.values())
    got = tw.saturate(*calm, calm[0], calm[1], 0.05, *[np.full(n, x) for x in limits.values()])
    assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])


@pytest.mark.parametrize("seed", SEEDS)
def test_integrate_unicycle(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 50
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 3.0)])
    v = awkward(rng, n, 0.5)
    omega = awkward(rng, n, 4.0)
    omega[:3] = [0.0, -0.0, 1e-300]  # straight ahead: sinc at 0
    for dt in (0.05, 1 / 60, 0.1):
        assert same_bits(tw.integrate_unicycle(poses, v, omega, dt), integrate_unicycle(poses, v, omega, dt))


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_step_frames(seed: int) -> None:
    """integrate_unicycle, then base_frames_into of its poses, in one call; a step that is not
    finite says so and leaves the frames as they were."""
    rng = np.random.default_rng(seed)
    n = 20
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 3.0)])
    v, omega = awkward(rng, n, 0.5), awkward(rng, n, 4.0)
    heights = np.full(n, 0.035)
    want = integrate_unicycle(poses, v, omega, 0.05)
    want_pos, want_quat = tw.base_frames(want, heights)
    new, pos, quat = np.empty((n, 3)), np.empty((n, 3)), np.zeros((n, 4))
    assert tw.step_frames(poses, v, omega, 0.05, heights, new, pos, quat) is True
    assert same_bits(new, want) and same_bits(pos, want_pos) and same_bits(quat, want_quat)
    v[3] = np.inf
    kept = pos.copy()
    assert tw.step_frames(poses, v, omega, 0.05, heights, new, pos, quat) is False
    assert same_bits(new, integrate_unicycle(poses, v, omega, 0.05)) and same_bits(pos, kept)


@pytest.mark.parametrize("mount", [0.0, 0.1])
def test_request_rays(mount: float) -> None:
    """The obstacle fan and the followers' sight lines of one tick in one call: each as its own twin writes it."""
    rng = np.random.default_rng(5)
    n, rays = 6, 16
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 3.0)])
    angles = fan_angles(rays, np.pi)
    ob = (angles, np.full(n, mount), rng.uniform(0.1, 0.2, (n, rays)), np.full(n, 1.5), np.full(n, 0.1), bool(mount))
    targets = np.array([-1, 0, 1, 2, 0, 4], dtype=np.int64)
    f = np.flatnonzero(targets >= 0)
    nb = (f, targets, np.full(len(f), mount), np.full(len(f), 0.133), np.full(len(f), 0.09), bool(mount))
    want_fan, want_sight = tw.obstacle_rays(poses, *ob), tw.follower_sight_lines(poses, *nb)
    starts, ends = np.empty((n * rays + len(f), 3)), np.empty((n * rays + len(f), 3))
    tw.request_rays(poses, *ob, *nb, starts[: n * rays], ends[: n * rays], starts[n * rays :], ends[n * rays :])
    assert same_bits(starts[: n * rays], want_fan[0]) and same_bits(ends[: n * rays], want_fan[1])
    assert same_bits(starts[n * rays :], want_sight[0]) and same_bits(ends[n * rays :], want_sight[1])


@pytest.mark.parametrize("seed", SEEDS)
def test_blend_and_mix(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 80
    alpha_s = rng.uniform(-0.5, 1.5, n)
    beta_a = rng.uniform(-0.5, 1.5, n)
    flags = [rng.random(n) < 0.5 for _ in range(4)]
    want = blend_weights(alpha_s, beta_a, *flags)
    got = tw.blend_weights(alpha_s, beta_a, *flags)
    for g, w in zip(got, (want.avoid, want.serial, want.parallel), strict=True):
        assert same_bits(g, w)
    terms = [awkward(rng, n) for _ in range(3)]
    terms[0][:3] = [np.nan, np.inf, -np.inf]  # a term with zero weight must not leak
    zero = np.zeros(n)
    for slots in (terms, [terms[0], zero, terms[2]]):
        numpy_sum = _mix(got[0] > 0.0, got[0], slots[0]) + _mix(got[1] > 0.0, got[1], slots[1])
        numpy_sum = numpy_sum + _mix(got[2] > 0.0, got[2], slots[2])
        assert same_bits(tw.mix(*got, *slots), numpy_sum)


@pytest.mark.parametrize("seed", SEEDS)
def test_blend(seed: int) -> None:
    """The compiled blend against LawTable.command's numpy blend: each of (v, omega) mixed,
    the singular flags of the slots with a positive weight."""
    rng = np.random.default_rng(seed)
    n = 120
    weights = [np.where(rng.random(n) < 0.3, 0.0, np.abs(awkward(rng, n, 1.0))) for _ in range(3)]
    weights[1][:2] = [-0.0, np.nan]
    v_terms, w_terms = ([awkward(rng, n) for _ in range(3)] for _ in range(2))
    v_terms[0][:3] = [np.nan, np.inf, -np.inf]
    flags = [rng.random(n) < 0.4 for _ in range(3)]
    v, w, singular = tw.blend(*weights, *v_terms, *w_terms, *flags)
    for got, terms in ((v, v_terms), (w, w_terms)):
        want = _mix(weights[0] > 0.0, weights[0], terms[0]) + _mix(weights[1] > 0.0, weights[1], terms[1])
        assert same_bits(got, want + _mix(weights[2] > 0.0, weights[2], terms[2]))
    want_flags = np.zeros(n, dtype=bool)
    for weight, f in zip(weights, flags, strict=True):
        want_flags |= (weight > 0.0) & f
    assert same_bits(singular, want_flags)


@pytest.mark.parametrize("seed", SEEDS)
def test_serial(seed: int) -> None:
    from fctl.controllers.serial import MIN_COS_BETA, MIN_DISTANCE, serial_law
    from fctl.registry.laws import LawInputs

    rng = np.random.default_rng(seed)
    n = 60
    beta = awkward(rng, n, 1.5)
    beta[:2] = [np.pi / 2, -np.pi / 2]  # on the singular set
    d = np.abs(awkward(rng, n, 1.0))
    d[2] = 0.0
    x = LawInputs(
        t=0.0, dt=0.05, d=d, beta=beta, gamma=awkward(rng, n, 1.0), lost=np.zeros(n, dtype=bool),
        v_target=awkward(rng, n, 0.3), omega_target=np.zeros(n), alpha=np.zeros(n),
        contour_seen=np.zeros(n, dtype=bool), obstacle_ranges=np.zeros((n, 1)),
        obstacle_hit=np.zeros((n, 1), dtype=bool), ray_angles=np.zeros(1), neighbours=None,
    )  # fmt: skip
    table = rng.uniform(0.1, 2.0, (n, 3))
    p = {"d0": table[:, 0], "beta0": table[:, 1] - 1.0, "k": table[:, 2]}  # column views, as the runner gives
    want = serial_law(x, p)
    got = tw.serial(x.d, x.beta, x.gamma, x.v_target, p["d0"], p["beta0"], p["k"], MIN_COS_BETA, MIN_DISTANCE)
    for g, w in zip(got, want, strict=True):
        assert same_bits(g, w)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.filterwarnings("ignore:invalid value encountered in remainder")
def test_avoid(seed: int) -> None:
    from fctl.controllers.avoid import avoid

    rng = np.random.default_rng(seed)
    alpha = np.concatenate([awkward(rng, 200, 8.0), [np.pi, 2 * np.pi, -np.pi, 0.0, -0.0, np.nan, np.inf, 1e-300]])
    k1, k2 = (np.abs(awkward(rng, len(alpha), 1.0)) for _ in range(2))
    for g, w in zip(tw.avoid(alpha, k1, k2), avoid(alpha, k1, k2), strict=True):
        assert same_bits(g, w)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.filterwarnings("ignore:invalid value encountered in remainder")
def test_parallel(seed: int) -> None:
    from fctl.controllers.parallel import parallel

    rng = np.random.default_rng(seed)
    n = 80
    d, beta, gamma, v_t, w_t, d0, k1, k2 = (awkward(rng, n, s) for s in (1.0, 4.0, 4.0, 0.3, 0.2, 1.0, 1.0, 1.0))
    beta0 = awkward(rng, n, 2.0)  # both sides, and signed zeros on the boundary of the mirror
    beta0[:4] = [np.pi / 2, -np.pi / 2, np.nan, -0.0]
    beta[4:8] = [np.pi / 2, -np.pi / 2, 3 * np.pi / 2, np.inf]  # on wrap's boundaries, and beyond
    want = parallel(d, beta, gamma, v_t, w_t, d0, beta0, k1, k2)
    got = tw.parallel(d, beta, gamma, v_t, w_t, d0, beta0, k1, k2)
    for g, w in zip(got, want, strict=True):
        assert same_bits(g, w)


@pytest.mark.parametrize("mount", [0.0, 0.095])
@pytest.mark.parametrize("seed", SEEDS[:3])
def test_sight_lines(seed: int, mount: float) -> None:
    rng = np.random.default_rng(seed)
    n = 30
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 3.0)])
    points = poses[rng.integers(0, n, n), :2] + rng.normal(0, 0.05, (n, 2))
    points[0] = poses[0, :2]  # a target on the sensor itself: distance floored
    want = sight_lines(poses, points, mount, 0.133, 0.09)
    m = np.full(n, mount)
    got = tw.sight_lines(poses, points, m, np.full(n, 0.133), np.full(n, 0.09), bool(mount))
    assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])


@pytest.mark.parametrize("mount", [0.0, 0.095])
def test_follower_sight_lines(mount: float) -> None:
    rng = np.random.default_rng(4)
    n = 12
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 3.0)])
    targets = rng.integers(-1, n, n).astype(np.int64)
    targets[0], poses[1] = 1, poses[0]  # a follower on top of its target
    f = np.flatnonzero(targets >= 0)
    m = len(f)
    want = sight_lines(poses[f], poses[targets[f], :2], mount, 0.133, 0.09)
    got = tw.follower_sight_lines(poses, f, targets, np.full(m, mount), np.full(m, 0.133), np.full(m, 0.09), bool(mount))
    assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])


def _fan(rng: np.random.Generator, n: int, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ranges and hits of n robots: walls (with and without noise), scattered hits, ranges on a
    0.1 m grid (ties in both argmins) or all equal; hit fractions from none to all."""
    kind = rng.integers(0, 4)
    if kind == 0:  # a wall x cos(phi) + y sin(phi) = dist in the robot's frame
        phi, dist = rng.uniform(-np.pi, np.pi, (n, 1)), rng.uniform(0.2, 1.5, (n, 1))
        facing = np.cos(angles[None, :] - phi)
        ranges = np.where(facing > 1e-3, dist / np.maximum(facing, 1e-3), 1.5)
        ranges = ranges + rng.normal(0.0, 0.01, ranges.shape) * (rng.random() < 0.5)
    elif kind == 1:
        ranges = rng.uniform(0.1, 1.5, (n, len(angles)))
    elif kind == 2:
        ranges = np.round(rng.uniform(0.1, 1.5, (n, len(angles))), 1)
    else:
        ranges = np.full((n, len(angles)), rng.choice([0.5, 1.0]))
    ranges = np.clip(ranges, 0.14, 1.5)
    hit = (rng.random(ranges.shape) < rng.choice([0.0, 0.1, 0.5, 0.9, 1.0])) & (ranges < 1.5)
    hit[rng.integers(0, n)] = rng.random() < 0.5  # a robot that sees all its rays or none
    hit[rng.integers(0, n)] = False
    hit[rng.integers(0, n), :] = False
    one = rng.integers(0, n)
    hit[one] = False
    hit[one, rng.integers(0, len(angles))] = True  # a single hit
    return ranges, hit


@pytest.mark.parametrize("rays", [1, 2, 3, 16, 31])
@pytest.mark.parametrize("seed", SEEDS[:4])
def test_contour_alpha(seed: int, rays: int) -> None:
    """Many random fans, each fitted with every window the twin takes and two gap / corner
    settings: alpha and seen bit for bit, and contour_alpha itself dispatching to the twin."""
    rng = np.random.default_rng(seed)
    for _ in range(25):
        angles = fan_angles(rays, float(rng.choice([np.pi, 2 * np.pi, 0.5])))
        ranges, hit = _fan(rng, int(rng.integers(1, 9)), angles)
        for window in range(tw.CONTOUR_MAX_WINDOW + 1):
            for gap, corner in ((GAP, CORNER), (1.0, 0.1)):
                want = contour_alpha(angles, ranges, hit, gap, corner, window)
                got = tw.contour_alpha(angles, ranges, hit, gap, corner, window)
                assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])
        with fast.using("numba"):
            got = contour_alpha(angles, ranges, hit)
        want = contour_alpha(angles, ranges, hit)
        assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])


def _joined_turns(angles: np.ndarray, ranges: np.ndarray, hit: np.ndarray, gap: float) -> np.ndarray:
    """numpy's |turn| at each bend between two joined segments (contour._runs' arithmetic), NaN elsewhere."""
    pts = np.stack([ranges * np.cos(angles), ranges * np.sin(angles)], axis=-1)
    seg = pts[:, 1:] - pts[:, :-1]
    joined = hit[:, 1:] & hit[:, :-1] & (np.linalg.norm(seg, axis=-1) <= gap)
    heading = np.arctan2(seg[..., 1], seg[..., 0])
    turn = np.abs(np.angle(np.exp(1j * (heading[:, 1:] - heading[:, :-1]))))
    return np.where(joined[:, 1:] & joined[:, :-1], turn, np.nan)


def test_contour_one_pass_hands_turns_at_the_corner_to_the_pieces() -> None:
    """A turn within TURN_MARGIN of the corner (the corner set to numpy's own turn, and a hair
    either side), and a segment of length zero: the one pass declines, the twin still agrees."""
    angles = fan_angles(16, np.pi)
    phi = np.array([[0.3], [-0.4]])
    ranges = np.clip(0.8 / np.maximum(np.cos(angles[None, :] - phi), 1e-3), 0.14, 1.5)
    ranges[:, 8:] *= 0.9  # a corner in each wall
    hit = ranges < 1.5
    turns = _joined_turns(angles, ranges, hit, 1.0)
    sharpest = float(np.nanmax(turns))
    for corner in (sharpest, np.nextafter(sharpest, 0.0), sharpest + 0.5 * tw.TURN_MARGIN):
        assert tw.contour_one_pass(angles, ranges, hit, 1.0, corner, 2) is None
        want = contour_alpha(angles, ranges, hit, 1.0, corner, 2)
        got = tw.contour_alpha(angles, ranges, hit, 1.0, corner, 2)
        assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])
    assert tw.contour_one_pass(angles, ranges, hit, 1.0, sharpest + 1e-6, 2) is not None
    twice = np.array([0.0, 0.0, 0.2, 0.4])  # two rays along one line: a segment of length zero
    flat, all_hit = np.full((1, 4), 0.7), np.ones((1, 4), dtype=bool)
    assert tw.contour_one_pass(twice, flat, all_hit, GAP, CORNER, 2) is None
    want = contour_alpha(twice, flat, all_hit)
    assert all(same_bits(g, w) for g, w in zip(tw.contour_alpha(twice, flat, all_hit, GAP, CORNER, 2), want, strict=True))


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_obstacle_sample(seed: int) -> None:
    """obstacle_sample (hits, clip and contour in one call) against obstacle_clean and the numpy
    contour, with the corner at numpy's sharpest turn (the contour's five pieces) and off it."""
    rng = np.random.default_rng(seed)
    n, r = 5, 16
    angles = fan_angles(r, np.pi)
    start = np.full((n, r), 0.133)
    span, reach = 1.5 - start, np.full((n, r), 1.5)
    phi = rng.uniform(-1.0, 1.0, (n, 1))
    walls = np.clip(rng.uniform(0.5, 1.0, (n, 1)) / np.maximum(np.cos(angles[None, :] - phi), 1e-3), 0.133, 1.5)
    frac = ((walls - start) / span).ravel()
    uid = np.where(frac < 1.0, rng.integers(1, 9, n * r), -1).astype(np.int64)
    uid[: r // 2] = -1  # the first robot sees half its fan, the last nothing
    uid[-r:] = -1
    robots = np.zeros(4, dtype=bool)
    robots[2] = True  # body 2 is a robot: ignored
    hit, ranges, nearest = tw.obstacle_clean(uid, frac, robots, start, span, reach)
    sharpest = float(np.nanmax(_joined_turns(angles, ranges, hit, GAP)))
    for corner in (CORNER, sharpest):
        got = tw.obstacle_sample(uid, frac, robots, start, span, reach, angles, GAP, corner, 2)
        want = (hit, ranges, nearest, *contour_alpha(angles, ranges, hit, GAP, corner, 2))
        assert all(same_bits(g, w) for g, w in zip(got, want, strict=True))
        assert want[4].any() and not want[4].all()


@pytest.mark.parametrize("rays", [0, 1, 16])
def test_contour_one_pass_without_hits(rays: int) -> None:
    """No robot sees anything (no candidates): alpha 0 and seen False on both paths, through
    the obstacle sensor's fused call as well."""
    angles = fan_angles(rays, np.pi) if rays else np.zeros(0)
    ranges, hit = np.full((3, rays), 1.5), np.zeros((3, rays), dtype=bool)
    want = contour_alpha(angles, ranges, hit)
    got = tw.contour_one_pass(angles, ranges, hit, GAP, CORNER, 2)
    assert got is not None and same_bits(got[0], want[0]) and same_bits(got[1], want[1])
    assert not want[1].any()


def test_contour_alpha_wider_window_stays_on_numpy() -> None:
    # numpy sums 2 * window + 2 >= 8 terms pairwise: no twin for that, the numpy path runs
    rng = np.random.default_rng(1)
    angles = fan_angles(16, np.pi)
    ranges, hit = _fan(rng, 6, angles)
    want = contour_alpha(angles, ranges, hit, window=4)
    with fast.using("numba"):
        got = contour_alpha(angles, ranges, hit, window=4)
    assert same_bits(got[0], want[0]) and same_bits(got[1], want[1])


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_safety(seed: int) -> None:
    from fctl.scenario.world import Box, World

    rng = np.random.default_rng(seed)
    n = 40
    xy = rng.uniform(-3, 3, (n, 3))[:, :2]  # a strided view, as poses[:, :2] is
    i, j, want = close_pairs(xy, 1.0)
    assert same_bits(tw.pair_distances(xy, i, j), want)
    world = World(name="w", boxes=tuple(Box(center=tuple(rng.uniform(-3, 3, 2)), size=(0.3, 0.5, 0.5)) for _ in range(5)))
    mon = SafetyMonitor(world, 0.128, n)
    xy[0] = mon.aabb[0, :2]  # on a box's corner: the bound is exactly 0
    assert same_bits(tw.clearance_lower_bound(xy, mon.aabb), mon.clearance_lower_bound(xy))


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_grid_contacts(seed: int) -> None:
    """A large team's close pairs and touching pairs in one compiled pass: numpy's grid
    (close_pairs) and radius test, the least distance bit for bit, on a crowd with centres on
    cell borders and on top of each other, at a cell of 1 m and one of 1.7 m."""
    rng = np.random.default_rng(seed)
    n = 600
    xy = rng.uniform(-6, 6, (n, 3))[:, :2]  # strided, as poses[:, :2] is
    xy[:60] = np.round(xy[:60] * 2) / 2
    xy[60:70] = xy[70:80]
    radius = rng.uniform(0.1, 0.5, n)
    for cell in (1.0, 1.7):
        i, j, d = close_pairs(xy, cell)
        touch = d < radius[i] + radius[j]
        low, a, b = tw.grid_contacts(xy, cell, radius)
        assert same_bits(np.array(low), d.min())
        assert sorted(zip(a.tolist(), b.tolist(), strict=True)) == sorted(zip(i[touch].tolist(), j[touch].tolist(), strict=True))
    assert tw.grid_contacts(xy + 100.0, 1.0, radius)[0] == close_pairs(xy + 100.0, 1.0)[2].min()
    assert tw.grid_contacts(xy * 1e-3, 1.0, radius)[1].size == n * (n - 1) // 2  # every pair in one cell, touching


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_safety_quiet_test(seed: int) -> None:
    """A check's pair contacts and obstacle bounds (safety.pair_contacts, obstacle_bounds) on
    both paths, for a run alone and a stack of runs, each robot its own radius or one for all,
    with minima so far that some distances are below."""
    from fctl.engine import safety
    from fctl.scenario.world import Box, World

    rng = np.random.default_rng(seed)
    world = World(name="w", boxes=tuple(Box(center=tuple(rng.uniform(-2, 2, 2)), size=(0.3, 0.5, 0.5)) for _ in range(3)))
    n = 6
    for count, radius in ((1, 0.15), (3, 0.15), (1, rng.uniform(0.1, 0.3, n)), (3, rng.uniform(0.1, 0.3, n))):
        mons = [SafetyMonitor(world, radius, n) for _ in range(count)]
        runs = [type("Run", (), {"safety": mon, "stop_on_contact": False, "stopped": np.zeros(n, bool), "emit": print})() for mon in mons]
        stack = safety.SafetyStack.of(runs)
        xy = rng.uniform(-2, 2, (count * n, 3))[:, :2]  # strided, as poses[:, :2] is
        xy[0] = mons[0].aabb[0, :2]  # on a box's corner: the bound is exactly 0
        xy[1, 0] = np.nan
        xy[3] = xy[2] + 0.05  # a touching pair
        for mon in mons:
            mon.min_robot_distance, mon.min_obstacle_distance = 0.6, 0.3
        want = safety.pair_contacts(stack, xy), safety.obstacle_bounds(stack, xy)
        with fast.using("numba"):
            got = safety.pair_contacts(stack, xy), safety.obstacle_bounds(stack, xy)
        (dist, touch, below), (bound, low) = got
        assert same_bits(dist, want[0][0]) and same_bits(touch, want[0][1]) and below is want[0][2]
        assert same_bits(bound, want[1][0]) and low is want[1][1]
        assert below and low and touch.any() and not touch.all()  # each test has both outcomes


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_safety_check_of_a_run_alone(seed: int) -> None:
    """check_members of a run alone, twins on and off, over checks that lower the closest
    obstacle distance (the exact clearances merged in one call): the minima bit for bit, the
    contacts and the events, with a robot at exactly zero clearance (numpy's min decides its
    sign), one at NaN and one inside a box."""
    from fctl.engine.safety import check_members
    from fctl.scenario.world import Box, World

    rng = np.random.default_rng(seed)
    world = World(name="w", boxes=(Box(center=(0.5, 0.5), size=(1.0, 1.0, 0.5)), Box(center=(-2.0, 1.0), size=(0.5, 2.0, 0.5))))
    n, radius = 4, 0.25
    far = np.array([[3.0, 3.0], [5.0, 5.0], [6.0, -4.0], [-5.0, 4.0]])
    steps = [far, far + (-1.0, -2.5), far + (-1.75, -2.5), *(rng.uniform(-3, 3, (n, 3))[:, :2] for _ in range(3))]
    steps[1][1, 0] = np.nan
    # robot 1 a quarter metre from the box's side: clearance exactly 0, the closest so far
    assert tuple(steps[2][0]) == (1.25, 0.5)
    steps[4][2] = (0.5, 0.75)  # inside the box
    runs = {}
    for kind in ("numpy", "numba"):
        events: list[dict] = []
        mon = SafetyMonitor(world, radius, n)
        run = type("Run", (), {"safety": mon, "stop_on_contact": True, "stopped": np.zeros(n, bool), "emit": events.append})()
        seen = []
        with fast.using(kind):
            for k, xy in enumerate(steps):
                check_members([run], 0.05 * k, xy)
                seen.append((mon.min_obstacle_distance, mon.min_robot_distance, mon.touching_obstacle.copy(), run.stopped.copy()))
        runs[kind] = (seen, events)
    (want, want_events), (got, got_events) = runs["numpy"], runs["numba"]
    assert got_events == want_events and any(e["with"] == "obstacle" for e in want_events if e["kind"] == "collision")
    for a, b in zip(got, want, strict=True):
        assert same_bits(np.float64(a[0]), np.float64(b[0])) and same_bits(np.float64(a[1]), np.float64(b[1]))
        assert same_bits(a[2], b[2]) and same_bits(a[3], b[3])
    assert want[2][0] == 0.0 and want[4][0] < 0.0  # a zero closest distance, then a contact
    low = np.array([np.inf])
    assert tw.merge_clearances(np.zeros(2), np.full(2, np.inf), np.array([0.25, 1.0]), np.full(2, 0.25), low)[2] is False
    assert low[0] == np.inf  # numpy's min lowers it


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_outside_bounds(seed: int) -> None:
    from fctl.scenario.world import Bounds

    rng = np.random.default_rng(seed)
    bounds = Bounds(-2.0, 3.0, -1.5, 0.5)
    xy = np.column_stack([awkward(rng, 300), awkward(rng, 300), np.zeros(300)])[:, :2]  # strided
    xy[:6] = [[-2.0, 0.0], [3.0, 0.5], [np.nan, 0.0], [0.0, -np.inf], [np.inf, 0.0], [-2.0 - 1e-15, -1.5]]
    want = outside_bounds(xy, bounds)
    assert 0 < want.sum() < len(xy)  # some inside, on the limits, outside
    assert same_bits(tw.outside_bounds(xy, -2.0, 3.0, -1.5, 0.5), want)


@pytest.mark.parametrize("profile", ["diffdrive", "small"])
@pytest.mark.parametrize("seed", SEEDS[:3])
def test_obstacle_sensor(seed: int, profile: str) -> None:
    """ObstacleSensorModel.rays and .update, twins on and off, with noise and ignored robots."""
    from fctl.scenario.spec import ObstacleSensor
    from fctl.sensing.obstacle import ObstacleSensorModel
    from fctl.sim import named_profile

    prof = named_profile(profile)
    rng = np.random.default_rng(seed)
    n = 6
    poses = np.column_stack([awkward(rng, n), awkward(rng, n), awkward(rng, n, 3.0)])
    uids = rng.integers(-1, 12, (3, n * 16)).astype(np.int64)
    fracs = rng.uniform(0, 1, (3, n * 16))
    robots = np.arange(1, n + 1, dtype=np.int64)
    for noise in (0.0, 0.01):
        spec = ObstacleSensor(rays=16, fov=np.pi, range=1.5, noise=noise, ignore_robots=True)
        runs = []
        for kind in ("numpy", "numba"):
            with fast.using(kind):
                model = ObstacleSensorModel(spec, n, prof.radius, prof.obstacle_mount.z, np.random.default_rng(7), mount_x=prof.obstacle_mount.x)
                out = [model.rays(poses)]
                for k in range(3):
                    r = model.update(0.05 * k, uids[k], fracs[k], robots)
                    out.append((r.ranges, r.hit, r.nearest, r.alpha, r.seen))
                runs.append(out)
        for a, b in zip(runs[0], runs[1], strict=True):
            for x, y in zip(a, b, strict=True):
                assert same_bits(x, y)


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_neighbour_sensor(seed: int) -> None:
    """NeighbourSensorModel.rays and .update (clean sensors with and without line of sight, a
    noisy one), on and off."""
    from fctl.scenario.spec import NeighbourSensor

    n = 8
    targets = np.array([-1, 0, 1, 2, 0, 4, 5, 6], dtype=np.int64)
    robots = np.arange(1, n + 1, dtype=np.int64)
    clean = NeighbourSensor(range=1.2, fov=np.deg2rad(120), line_of_sight=True, bias_d=0.01)
    noisy = NeighbourSensor(range=1.2, fov=np.deg2rad(120), line_of_sight=True, noise_d=0.01, noise_beta=0.02, noise_gamma=0.0)
    blind = NeighbourSensor(range=1.2, fov=np.deg2rad(120), bias_beta=-0.02)  # no line of sight
    for spec in (clean, noisy, blind):
        _compare_neighbour_paths(spec, seed, n, targets, robots)


def test_neighbour_sensor_at_its_limits() -> None:
    """Targets exactly at the range and on the field of view's edges (headings a hair either
    side), and a sample where every target is out of range: both paths agree, and the limits
    are met (some visible there, some lost)."""
    from fctl.scenario.spec import NeighbourSensor
    from fctl.sensing.neighbour import NeighbourSensorModel

    half = np.deg2rad(120) / 2
    spec = NeighbourSensor(range=1.0, fov=2 * half, line_of_sight=False)
    targets = np.array([-1, 0, 0, 0, 0, 0, 0], dtype=np.int64)
    robots = np.arange(1, 8, dtype=np.int64)
    # robot 0 at the origin; the others 1 m to its -x (range exactly 1) facing it but turned by
    # about half the field of view, then one twice the range away
    headings = [0.0, half, -half, np.nextafter(half, 0.0), np.nextafter(half, 4.0), 0.0, half - 1e-12]
    near = np.array([[0.0, 0.0, 0.0]] + [[-1.0, 0.0, h] for h in headings[1:]])
    near[5, 0] = -2.0
    far = near * (1.0, 1.0, 1.0) + np.array([[0.0, 0.0, 0.0]] + [[-5.0, 0.0, 0.0]] * 6)
    results = []
    for kind in ("numpy", "numba"):
        with fast.using(kind):
            model = NeighbourSensorModel(spec, targets, 0.128, 0.09, np.random.default_rng(3))
            out = []
            for poses in (near, far):
                r = model.update(0.0, poses, None, robots)
                out.append((r.d, r.beta, r.gamma, r.lost, r.ever_seen))
            results.append(out)
    for a, b in zip(*results, strict=True):
        for x, y in zip(a, b, strict=True):
            assert same_bits(x, y)
    lost_near, lost_far = results[0][0][3], results[0][1][3]
    assert lost_near[5] and not lost_near[1:5].all() and lost_near[1:5].any()
    assert lost_far[1:].all()  # everyone out of range


def _compare_neighbour_paths(spec, seed, n, targets, robots) -> None:  # type: ignore[no-untyped-def]
    from fctl.sensing.neighbour import NeighbourSensorModel

    runs = []
    for kind in ("numpy", "numba"):
        with fast.using(kind):
            model = NeighbourSensorModel(spec, targets, 0.128, 0.09, np.random.default_rng(3))
            out = []
            step = np.random.default_rng(seed)
            for k in range(4):
                poses = np.column_stack([awkward(step, n, 0.8), awkward(step, n, 0.8), awkward(step, n, 3.0)])
                out.append(model.rays(poses))
                los = np.where(step.random(len(model.followers)) < 0.8, robots[targets[model.followers]], 99)
                r = model.update(0.0, poses, los if k < 3 else None, robots)  # None: no ray cast this tick
                out.append((r.d, r.beta, r.gamma, r.lost, r.ever_seen))
            runs.append(out)
    for a, b in zip(runs[0], runs[1], strict=True):
        for x, y in zip(a, b, strict=True):
            assert same_bits(x, y)


def test_base_frames() -> None:
    rng = np.random.default_rng(0)
    target = np.column_stack([awkward(rng, 20), awkward(rng, 20), awkward(rng, 20, 4.0)])
    pos, quat = tw.base_frames(target, np.full(20, 0.035))
    assert same_bits(quat[:, 2], np.sin(0.5 * target[:, 2])) and same_bits(quat[:, 3], np.cos(0.5 * target[:, 2]))
    assert same_bits(quat[:, :2], np.zeros((20, 2))) and same_bits(pos[:, :2], target[:, :2])
    assert same_bits(pos[:, 2], np.full(20, 0.035))


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_kernel_flags(seed: int) -> None:
    """The decide step's position error and the parked / singular bookkeeping."""
    from fctl.results.measures import position_error

    rng = np.random.default_rng(seed)
    n = 30
    followers = rng.random(n) < 0.8
    d, beta, d0, beta0 = (awkward(rng, n) for _ in range(4))
    want = np.where(followers, position_error(d, beta, d0, beta0), 0.0)
    assert same_bits(tw.follower_error(followers, d, beta, d0, beta0), want)
    v_sent = np.where(rng.random(n) < 0.5, 0.0, rng.normal(0, 1e-8, n))  # some below 1e-9, some not
    w_sent = np.where(rng.random(n) < 0.5, -0.0, rng.normal(0, 1e-8, n))
    tgt = rng.integers(0, n, n).astype(np.int64)
    since = rng.uniform(0, 3, n)
    parallel, before, singular, singular_before = (rng.random(n) < 0.5 for _ in range(4))
    t = 3.5
    still = (np.abs(v_sent[tgt]) < 1e-9) & (np.abs(w_sent[tgt]) < 1e-9)
    want_since = np.where(still, since, t)
    want_parked = followers & parallel & (t - want_since >= 1.0)
    want_news = bool((want_parked & ~before).any() or (singular & ~singular_before).any())
    got = tw.parked_flags(v_sent, w_sent, tgt, since, t, followers, parallel, 1.0, before, singular, singular_before)
    assert same_bits(got[0], want_since) and same_bits(got[1], want_parked) and got[2] == want_news
    quiet = tw.parked_flags(v_sent, w_sent, tgt, since, t, followers, parallel, 1.0, want_parked | before, singular & singular_before, singular_before)
    assert quiet[2] is False


@pytest.mark.parametrize("name", ["passage", "cluttered", "wall", "long_wall", "swarm_clutter"])
def test_signed_distance(name: str) -> None:
    from pathlib import Path

    from fctl.scenario.world import load_world

    world = load_world(Path(__file__).resolve().parents[2] / "worlds" / f"{name}.yaml")
    rings = world.outlines()[0]
    a = np.concatenate([ring[:-1] for ring in rings])
    b = np.concatenate([ring[1:] for ring in rings])
    rng = np.random.default_rng(len(name))
    lo, hi = np.vstack([a, b]).min(axis=0) - 2.0, np.vstack([a, b]).max(axis=0) + 2.0
    points = rng.uniform(lo, hi, (400, 2))
    # On the outlines too: every vertex, every edge's midpoint, a point on the crossing ray's line.
    points = np.vstack([points, a, 0.5 * (a + b), np.column_stack([a[:, 0] - 1.0, a[:, 1]])])
    want = world.signed_distance(points)
    with fast.using("numba"):
        got = world.signed_distance(points)
    assert np.isfinite(want).all() and (want < 0).any() and (want > 0).any()
    assert same_bits(got, want)


def test_count_mode_time() -> None:
    """The twin adds dt in place where numpy's fancy-indexed += does, to the same bits."""
    rng = np.random.default_rng(3)
    want = rng.uniform(0.0, 100.0, (50, 6))
    got = want.copy()
    for _ in range(30):
        mode = rng.integers(0, 6, 50)
        want[np.arange(50), mode] += 0.05
        tw.count_mode_time(got, mode, 0.05)
    assert same_bits(got, want)
