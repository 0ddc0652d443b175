"""Pair finding for collision checks: the grid agrees with brute force."""

import numpy as np
import pytest

from fctl.engine import safety


@pytest.mark.parametrize("n", [300, 1000], ids=lambda n: f"n={n}")
def test_grid_pairs_match_brute_force(n):
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 25, (n, 2))
    i, j, d = safety.close_pairs(xy, 1.0)
    got = set(zip(i.tolist(), j.tolist(), strict=True))
    diff = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    a, b = np.nonzero(np.triu(diff < 1.0, k=1))
    assert got == set(zip(a.tolist(), b.tolist(), strict=True))
    np.testing.assert_allclose(d, diff[i, j])


def test_culled_clearances_keep_the_exact_minimum_and_every_contact():
    from fctl.scenario.world import Box, Cylinder, Wall, World

    world = World(
        name="w",
        walls=(Wall((0.0, 5.0), (10.0, 6.0), 0.2, 0.5),),
        boxes=(Box((3.0, -2.0), (1.0, 2.0, 0.5), 0.4),),
        cylinders=(Cylinder((-4.0, 1.0), 0.5),),
    )
    rng = np.random.default_rng(0)
    n = 300
    monitor = safety.SafetyMonitor(world, 0.128, n)
    events = []
    start = rng.uniform(-10, 15, (n, 2))
    true_min = np.inf
    touching = np.zeros(n, bool)
    expected_contacts = 0
    for k in range(30):
        xy = start + 0.3 * k * rng.standard_normal((n, 2))
        poses = np.column_stack([xy, np.zeros(n)])
        monitor.check(k * 0.05, poses, events.append)
        exact = world.signed_distance(xy) - 0.128
        true_min = min(true_min, exact.min())
        expected_contacts += int((exact < 0)[~touching].sum())
        touching = exact < 0
    assert monitor.min_obstacle_distance == true_min
    assert sum(e["with"] == "obstacle" for e in events) == expected_contacts > 0


class _Run:
    """A run as ``check_members`` sees it: a monitor, its events, its stop policy."""

    def __init__(self, world, radius, n: int, stop: bool) -> None:
        self.safety = safety.SafetyMonitor(world, radius, n)
        self.events: list[dict] = []
        self.stop_on_contact = stop
        self.stopped = np.zeros(n, dtype=bool)

    def emit(self, record: dict) -> None:
        self.events.append(record)


def _state(run: _Run) -> tuple:
    mon = run.safety
    return (
        run.events, run.stopped.tolist(), mon.collisions, mon.out_of_bounds, mon.min_robot_distance,
        mon.min_obstacle_distance, mon.touching_obstacle.tolist(), mon.outside.tolist(),
        sorted(mon.touching_pairs), mon.in_contact().tolist(),
    )


@pytest.mark.parametrize("kind", ["numpy", "numba"])
@pytest.mark.parametrize("mixed", [False, True], ids=["one radius", "a radius per robot"])
def test_runs_checked_together_are_each_run_checked_alone(mixed: bool, kind: str) -> None:
    """Events, their order, counts, minima and stops of M runs checked in one call equal each
    run's own checks, also once a run is dead (left alone) and once the call checks a subset
    (a new stack of those runs, their state carried over), on both paths."""
    from fctl import fast

    if kind == "numba":
        pytest.importorskip("numba")
    with fast.using(kind):
        _check_together_and_alone(mixed)


def _check_together_and_alone(mixed: bool) -> None:
    from fctl.scenario.world import Bounds, Box, World

    world = World(name="w", boxes=(Box((1.0, 0.0), (0.6, 0.6, 0.5)),), bounds=Bounds(-2.0, 3.0, -2.0, 2.0))
    m, n = 6, 4
    radius = np.array([0.1, 0.15, 0.1, 0.2]) if mixed else 0.12
    together = [_Run(world, radius, n, stop=k % 2 == 0) for k in range(m)]
    alone = [_Run(world, radius, n, stop=k % 2 == 0) for k in range(m)]
    rng = np.random.default_rng(3)
    xy = rng.uniform(-1.5, 2.5, (m, n, 2))
    dead: set[int] = set()
    low_robot, low_obstacle = np.full(m, np.inf), np.full(m, np.inf)  # the oracle's minima
    i, j = np.triu_indices(n, k=1)
    for tick in range(60):
        xy += 0.15 * rng.standard_normal((m, n, 2))
        t = tick * 0.05
        if tick == 20:
            dead.add(2)
        if tick >= 20:  # the dead run's robots on top of each other inside the box: nothing changes
            xy[2] = [1.0, 0.0]
        live = list(range(m)) if tick < 40 else [0, 1, 3, 5]  # a subset, as Contacts checks
        safety.check_members([together[k] for k in live], t, xy[live].reshape(-1, 2), dead={live.index(k) for k in dead if k in live})
        for k in live:
            if k not in dead:
                safety.check_members([alone[k]], t, xy[k])
                low_robot[k] = min(low_robot[k], np.hypot(*(xy[k, i] - xy[k, j]).T).min())
                low_obstacle[k] = min(low_obstacle[k], (world.signed_distance(xy[k]) - radius).min())
    for k in range(m):
        assert _state(together[k]) == _state(alone[k]), k
        assert together[k].safety.min_robot_distance == low_robot[k]
        assert together[k].safety.min_obstacle_distance == low_obstacle[k]
    kinds = {e["kind"] for r in together for e in r.events}
    assert {"collision", "out_of_bounds", "stopped"} <= kinds
    assert any(e.get("with") == "obstacle" for r in together for e in r.events)
    assert together[2].events and together[2].events[-1]["t"] < 1.0  # dead from t = 1 on


def test_the_stacked_stop_flags_are_a_new_array_when_a_robot_stops() -> None:
    from fctl.scenario.world import World

    world = World(name="w")
    runs = [_Run(world, 0.1, 2, stop=True) for _ in range(3)]
    apart = np.array([[0.0, 0.0], [1.0, 0.0]] * 3)
    first = safety.check_members(runs, 0.0, apart)
    assert first is not None and not first.any()
    assert safety.check_members(runs, 0.05, apart) is first  # nothing stopped: the same array
    close = apart.copy()
    close[3] = [0.05, 0.0]  # run 1's robots touch
    stopped = safety.check_members(runs, 0.1, close)
    assert stopped is not first and not first.any()
    assert stopped.tolist() == [False, False, True, True, False, False]
    assert [e["kind"] for e in runs[1].events] == ["collision", "stopped", "stopped"]


@pytest.mark.parametrize("kind", ["numpy", "numba"])
def test_a_run_at_rest_in_contact_reports_each_change_once(kind: str) -> None:
    """A run alone whose robots stay in contact reports the contact and the stops once; a
    contact reported again after its monitor's pairs or the run's stop flags are set anew, and
    a contact that ends and starts again, are new."""
    from fctl import fast
    from fctl.scenario.world import Box, World

    if kind == "numba":
        pytest.importorskip("numba")
    world = World(name="w", boxes=(Box((2.0, 0.0), (0.4, 0.4, 0.5)),))
    run = _Run(world, 0.1, 3, stop=True)
    rest = np.array([[0.0, 0.0], [0.15, 0.0], [1.0, 0.0]])
    kinds = lambda: [(e["kind"], e["robot"], e.get("with")) for e in run.events]  # noqa: E731
    with fast.using(kind):
        for k in range(5):
            assert safety.check_members([run], 0.05 * k, rest) is run.stopped
        assert kinds() == [("collision", 1, 2), ("stopped", 1, None), ("stopped", 2, None)]
        run.safety.touching_pairs = set()  # as a fresh monitor's: the contact is new again
        run.stopped = np.zeros(3, dtype=bool)  # nobody stopped: both are stopped again
        safety.check_members([run], 0.25, rest)
        safety.check_members([run], 0.3, rest)
        assert kinds()[3:] == [("collision", 1, 2), ("stopped", 1, None), ("stopped", 2, None)]
        apart, again = rest.copy(), rest.copy()
        apart[1, 0] = 0.5
        again[2] = [1.75, 0.0]  # robot 3 against the box, robots 1 and 2 touching again
        for t, xy in ((0.35, apart), (0.4, again), (0.45, again)):
            safety.check_members([run], t, xy)
    assert kinds()[6:] == [("collision", 1, 2), ("collision", 3, "obstacle"), ("stopped", 3, None)]
    assert run.safety.collisions == 4 and sorted(run.safety.touching_pairs) == [(0, 1)]
    assert run.safety.in_contact().tolist() == [True, True, True]


@pytest.mark.parametrize("kind", ["numpy", "numba"])
@pytest.mark.parametrize("mixed", [False, True], ids=["one radius", "a radius per robot"])
def test_a_dense_crowd_through_the_grid_finds_every_contact_and_the_exact_minimum(mixed: bool, kind: str) -> None:
    """A team past the all-pairs size (the grid's checks), crowded so that cells hold several
    robots and many pairs touch, some centres on cell borders and some on top of each other:
    every check's touching pairs, each new contact's event and the closest distance are brute
    force's, on both paths, and the stop policy stops exactly the robots in contact."""
    from fctl import fast
    from fctl.scenario.world import World

    if kind == "numba":
        pytest.importorskip("numba")
    n = 2 * safety.BRUTE_FORCE_BELOW
    rng = np.random.default_rng(21)
    radius = rng.uniform(0.1, 0.4, n) if mixed else 0.25
    reach = radius[:, None] + radius[None, :] if mixed else 0.5
    run = _Run(World(name="w"), radius, n, stop=True)
    xy = rng.uniform(-4.0, 4.0, (n, 2))
    expected_pairs: set[tuple[int, int]] = set()
    collisions, low = 0, np.inf
    with fast.using(kind):
        for k in range(8):
            xy = xy + 0.2 * rng.standard_normal((n, 2))
            xy[:40] = np.round(xy[:40])  # on the corners of the 1 m cells
            xy[40:45] = xy[45:50]  # five pairs at distance 0
            safety.check_members([run], 0.2 * k, xy)
            dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
            a, b = np.nonzero(np.triu(dist < reach, k=1))
            pairs = set(zip(a.tolist(), b.tolist(), strict=True))
            collisions += len(pairs - expected_pairs)
            expected_pairs = pairs
            low = min(low, dist[np.triu_indices(n, k=1)].min())
            assert run.safety.touching_pairs == pairs
    assert run.safety.min_robot_distance == low == 0.0
    robot_events = [e for e in run.events if e["kind"] == "collision"]
    assert len(robot_events) == run.safety.collisions == collisions > 100
    touched = {r for pair in expected_pairs for r in pair}
    assert touched <= set(np.flatnonzero(run.stopped).tolist())
    assert sum(e["kind"] == "stopped" for e in run.events) == int(run.stopped.sum())


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast")  # numpy's grid of a NaN centre
def test_the_compiled_grid_leaves_centres_out_of_its_reach_to_numpy() -> None:
    """A centre that is not finite or lies past the compiled grid's cells: the check takes
    numpy's grid (the same contacts), not the compiled one."""
    from fctl import fast
    from fctl.scenario.world import World

    pytest.importorskip("numba")
    n = safety.BRUTE_FORCE_BELOW
    xy = np.column_stack([np.arange(n) * 0.3, np.zeros(n)])
    states = []
    for far in (np.nan, 1e300):
        xy[-1] = [far, 0.0]
        for kind in ("numpy", "numba"):
            run = _Run(World(name="w"), 0.2, n, stop=False)
            with fast.using(kind):
                safety.check_members([run], 0.0, xy)
            states.append(_state(run))
    assert states[0] == states[1] and states[2] == states[3]
    assert len(states[0][8]) == n - 2  # each neighbour pair 0.3 m apart touches, not the far robot


def _quiet_world(kind: str):  # type: ignore[no-untyped-def]
    from fctl.scenario.world import Bounds, Box, Cylinder, Polygon, World

    bounds = Bounds(-2.0, 3.0, -2.0, 2.0)
    if kind == "box":
        return World(name="w", boxes=(Box((1.0, 0.0), (0.6, 0.6, 0.5)),), bounds=bounds)
    if kind == "polygons":
        return World(
            name="w", boxes=(Box((1.0, 0.0), (0.6, 0.6, 0.5), yaw=0.4),), polygons=(Polygon(((-1.0, 0.8), (0.0, 1.2), (-0.5, 1.6))),), bounds=bounds
        )
    if kind == "cylinder":
        return World(name="w", boxes=(Box((1.0, 0.0), (0.6, 0.6, 0.5)),), cylinders=(Cylinder((-0.5, 1.0), 0.3),), bounds=bounds)
    return World(name="w", bounds=bounds)  # no obstacle


@pytest.mark.parametrize("world", ["box", "polygons", "cylinder", "empty"])
@pytest.mark.parametrize("stop", [False, True], ids=["collisions report", "collisions stop"])
def test_a_small_teams_quiet_checks_change_nothing_the_full_check_would(stop: bool, world: str) -> None:
    """A run alone whose check finds nothing to report, as its last one did, is passed by one
    compiled test (``quiet_check``), which also lowers the closest distances: over a walk of
    quiet stretches, new minima, contacts, leaving and re-entering the bounds, everything it
    reports and keeps equals the full check's, in worlds of polygons, with a cylinder (whose
    distances only the full check measures) and without obstacles."""
    pytest.importorskip("numba")
    from fctl import fast
    from fctl.fast import layout, numba_twins

    n = 4
    quick, full = _Run(_quiet_world(world), 0.12, n, stop), _Run(_quiet_world(world), 0.12, n, stop)
    rng = np.random.default_rng(5)
    xy = np.array([[-1.5, -1.5], [-1.5, 1.5], [2.5, -1.5], [2.5, 1.5]])
    answers = []
    real = numba_twins.quiet_check

    def counted(*args):  # type: ignore[no-untyped-def]
        answers.append(real(*args))
        return answers[-1]

    with fast.using("numba"):
        for run in (quick, full):  # their stacks made (the same first check); full's full from then on
            safety.check_members([run], 0.0, xy)
        full.safety.stack.quiet = None
        numba_twins.quiet_check = counted
        try:
            for tick in range(400):
                xy = xy + 0.04 * rng.standard_normal((n, 2))
                if tick % 100 == 50:  # now and then a robot jumps next to the box or out of bounds
                    xy[tick // 100 % n] = [0.55, 0.0] if tick % 200 == 50 else [3.3, 0.0]
                t = tick * 0.05
                safety.check_members([quick], t, xy)
                safety.check_members([full], t, xy)
                assert _state(quick) == _state(full), tick
        finally:
            numba_twins.quiet_check = real
    quiet = [a for a in answers if a]
    assert len(quiet) > 100 and len(quiet) < len(answers)  # both ways taken
    assert any(a & layout.QUIET_ROBOT_BELOW for a in quiet)  # a closer pair, lowered by the quiet test
    if world != "empty":  # a robot nearer an obstacle than any before, without touching it
        assert any(a & layout.QUIET_OBSTACLE_BELOW for a in quiet) == (world != "cylinder")
    kinds = {e["kind"] for e in full.events}
    assert "out_of_bounds" in kinds and ("collision" in kinds) == (world != "empty")
