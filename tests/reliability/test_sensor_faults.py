"""Sensor faults set by configuration (``SensorFaults`` in ``fctl.scenario.spec``, the fault settings of
the mission language's ``neighbour`` and ``obstacle`` sections): each fault acts as documented,
and the formation stays bounded or reports the loss.

Oracles. Noise and bias are off, so a fault-free measurement equals the true state bit for bit
(``Results.d`` against ``Results.d_meas``). The obstacle sensor's readings are not in ``Results``;
the tests record them by wrapping ``TickKernel.sense`` (the wrapper only keeps the obstacle
reading of each tick that sampled the fan). Without an avoidance term the obstacle reading does not steer anyone, so a faulty run
and the clean run drive the same poses and their readings can be compared tick by tick.

Statistical checks (dropout and spike rates) allow four binomial standard deviations: the runs
are seeded, so they are exact repeats, and a tolerance that wide survives a change of seed.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import fctl
from fctl.dsl import compile_text
from fctl.engine.kernel import TickKernel
from fctl.errors import FctlError
from fctl.geometry import body_frame_error
from fctl.scenario.spec import ScheduleReference, SensorFaults
from fctl.scenario.world import Wall, World
from fctl.sensing.obstacle import START_MARGIN
from fctl.sim import named_profile
from fctl.sim.loop import Results

ARRAYS = (
    "t", "poses", "v", "omega", "d", "beta", "gamma",
    "d_meas", "beta_meas", "gamma_meas", "d0", "beta0",
)  # fmt: skip
RATE = 20.0  # control and sensor rate of every test scene: one sample per tick
# Followers start off their set-points (d0 = 0.8, beta0 = 0) so that the true relative state
# changes while a sensor is stuck; the leader speeds up and turns both ways.
NB_POSES = [(0.0, 0.0, 0.0), (-1.1, 0.25, 0.2), (-2.0, -0.2, -0.1)]
NB_LEADER = ScheduleReference(((0.0, 0.1, 0.0), (4.0, 0.15, 0.1), (9.0, 0.15, -0.08)))
NB_DURATION = 15.0
# A wall slanting away from the team's straight course (rising 0.1 m per metre): every robot's
# right-hand rays hit it, at ranges that grow as the team drives along +x at 0.3 m/s.
SLANT = World(name="slant", walls=(Wall(start=(-3.0, -0.5), end=(12.0, -2.0)),))
OB_POSES = [(0.0, 0.0, 0.0), (-0.8, 0.0, 0.0), (-1.6, 0.0, 0.0)]
OB_SENSOR: dict[str, Any] = {"rays": 16, "fov": math.pi, "range": 1.5}
OB_DURATION = 8.0
RADIUS = float(named_profile("ideal").radius)


def _binomial_tolerance(p: float, n: int) -> float:
    return 4.0 * math.sqrt(p * (1.0 - p) / n)


def _assert_finite(r: Results) -> None:
    for name in ARRAYS:
        assert np.all(np.isfinite(getattr(r, name))), name


def _position_error(r: Results) -> NDArray[np.float64]:
    """Followers' true position error (T, N - 1): where the target is in the follower's frame
    against where it should be (the body-frame error of eq. (3))."""
    ex, ey = body_frame_error(r.d, r.beta, r.d0, r.beta0)
    return np.hypot(ex, ey)[:, 1:]


def _edges(lost: NDArray[np.bool_]) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """(tick, robot id) where a follower's ``lost`` flag rises and where it falls."""
    before = np.vstack([np.zeros((1, lost.shape[1]), dtype=bool), lost[:-1]])
    rise = [(int(k), int(i) + 1) for k, i in zip(*np.nonzero(lost & ~before), strict=True)]
    fall = [(int(k), int(i) + 1) for k, i in zip(*np.nonzero(~lost & before), strict=True)]
    return rise, fall


def _events_at(r: Results, kind: str) -> list[tuple[int, int]]:
    return sorted((int(round(e["t"] * RATE)), e["robot"]) for e in r.events if e["kind"] == kind)


# ---- the neighbour sensor ---------------------------------------------------------------------


def _neighbour_run(
    make_scenario: Callable[..., Any], faults: SensorFaults, **options: Any
) -> Results:
    neighbour = {"faults": faults, **options.pop("neighbour", {})}
    sc = make_scenario(
        NB_POSES,
        {"serial": {"k": 1.0}},
        reference=NB_LEADER,
        duration=NB_DURATION,
        control_rate=RATE,
        neighbour=neighbour,
        # Written for robots that pass through each other (a stuck sensor may steer one into
        # another; the contact is logged): keep that meaning under the kinematic stop default.
        collisions="log",
        **options,
    )
    return fctl.simulate(sc)


@pytest.fixture(scope="module")
def clean_neighbour(make_scenario: Callable[..., Any]) -> Results:
    return _neighbour_run(make_scenario, SensorFaults())


def test_fault_free_neighbour_is_exact_and_converges(clean_neighbour: Results) -> None:
    """The baseline the fault tests compare against: measurement = truth, error -> 0."""
    r = clean_neighbour
    _assert_finite(r)
    assert np.array_equal(r.d_meas, r.d) and not r.lost.any() and r.events == []
    assert _position_error(r)[-1].max() < 1e-3


@pytest.mark.parametrize("policy", ["hold", "stop"], ids=["hold", "stop"])
@pytest.mark.parametrize("p", [0.1, 0.3], ids=["p0.1", "p0.3"])
def test_neighbour_dropout_is_reported_and_the_formation_stays_bounded(
    make_scenario: Callable[..., Any], p: float, policy: str
) -> None:
    r = _neighbour_run(make_scenario, SensorFaults(dropout=p), neighbour={"lost_policy": policy})
    _assert_finite(r)
    lost = r.lost[:, 1:]
    assert lost.any() and not r.lost[:, 0].any()  # the leader measures nothing, loses nothing
    # Every loss is an event, at the tick it happens, and every recovery too.
    rise, fall = _edges(r.lost)
    assert _events_at(r, "target_lost") == sorted(rise)
    assert _events_at(r, "target_found") == sorted(fall)
    assert r.summary["lost_count"] == len(rise)
    # While lost the sensor holds its last good sample.
    k, i = np.nonzero(r.lost[1:])
    assert np.array_equal(r.d_meas[1:][k, i], r.d_meas[:-1][k, i])
    if policy == "stop":
        # 'stop' commands (0, 0); the ideal profile's limits never bind, so 0 is applied.
        assert np.all(r.v[r.lost] == 0.0) and np.all(r.omega[r.lost] == 0.0)
    # Bounded after the start transient (0.55 m at t = 0). Measured from 5 s on: hold 0.046 m
    # (p = 0.1) and 0.097 m (p = 0.3); stop, which halts on every lost sample, 0.12 m and 0.37 m.
    late = _position_error(r)[int(5 * RATE) :].max()
    assert late < {"hold": 0.15, "stop": 0.5}[policy], late


@pytest.mark.parametrize("p", [0.1, 0.3], ids=["p0.1", "p0.3"])
def test_neighbour_dropout_loses_each_sample_with_the_configured_probability(
    make_scenario: Callable[..., Any], p: float
) -> None:
    """SensorFaults and docs/language.md: dropout is 'the probability that a sample is lost'."""
    r = _neighbour_run(make_scenario, SensorFaults(dropout=p))
    lost = r.lost[:, 1:]
    assert abs(lost.mean() - p) < _binomial_tolerance(p, lost.size), lost.mean()


@pytest.mark.parametrize(
    ("window", "bound"),
    [((1.0, 4.0), 1.0), ((0.0, 1.5), 1.5), ((6.0, 9.0), 0.15)],
    ids=["while-converging", "from-start", "while-turning"],
)
def test_neighbour_stuck_repeats_one_sample_while_the_truth_moves(
    make_scenario: Callable[..., Any],
    clean_neighbour: Results,
    window: tuple[float, float],
    bound: float,
) -> None:
    r = _neighbour_run(make_scenario, SensorFaults(stuck=window))
    _assert_finite(r)
    inside = (r.t >= window[0] - 1e-9) & (r.t < window[1] - 1e-9)
    after = ~inside & (r.t > window[0])
    first, last = np.flatnonzero(inside)[[0, -1]]
    assert not r.lost.any()  # a stuck sensor still reports a target
    for meas, true in ((r.d_meas, r.d), (r.beta_meas, r.beta), (r.gamma_meas, r.gamma)):
        # The sample taken when the sensor stuck, repeated to the end of the window ...
        assert np.array_equal(meas[inside], np.broadcast_to(true[first], meas[inside].shape))
        # ... and the true value again as soon as it ends.
        assert np.array_equal(meas[after], true[after])
    # The fault acted: steering on the frozen sample, the followers drift off the set-point the
    # fault-free run holds (measured at the window's end: 0.44-0.65 m, 0.32-1.0 m, 0.028-0.063 m
    # against 0.01 m, 0.12 m, 0.0004 m fault-free).
    err, clean = _position_error(r), _position_error(clean_neighbour)
    assert np.all((err[last] > 2.0 * clean[last]) & (err[last] > 0.015)), (err[last], clean[last])
    # Bounded while stuck (measured 0.67 m, 1.02 m, 0.063 m), converged again by the end.
    assert err[inside].max() < bound and err[-1].max() < 0.01, (err[inside].max(), err[-1])


@pytest.mark.parametrize(
    ("prob", "size", "profile", "bound"),
    [(0.05, 0.3, "ideal", 0.12), (0.2, 0.1, "ideal", 0.12), (0.05, 0.3, "diffdrive", 0.6)],
    ids=["rare-large-ideal", "frequent-small-ideal", "rare-large-diffdrive"],
)
def test_neighbour_spikes_are_outliers_of_the_configured_size(
    make_scenario: Callable[..., Any], prob: float, size: float, profile: str, bound: float
) -> None:
    r = _neighbour_run(
        make_scenario, SensorFaults(spike_prob=prob, spike_size=size), profile=profile
    )
    _assert_finite(r)
    # Each component is spiked on its own (d in m; beta, gamma in rad), by exactly +-size.
    for meas, true, wrapped in (
        (r.d_meas, r.d, False),
        (r.beta_meas, r.beta, True),
        (r.gamma_meas, r.gamma, True),
    ):
        diff = (meas - true)[:, 1:]
        if wrapped:
            diff = np.angle(np.exp(1j * diff))
        spiked = np.abs(diff) > 1e-9
        assert np.allclose(np.abs(diff[spiked]), size, atol=1e-9)
        assert (diff > 0).any() and (diff < 0).any()  # both signs
        assert abs(spiked.mean() - prob) < _binomial_tolerance(prob, spiked.size), spiked.mean()
    assert not r.lost.any()
    # Bounded: measured 0.08 m (ideal) and 0.55 m, the start error (diffdrive's limits bind).
    late = _position_error(r)[int(5 * RATE) :].max()
    assert late < bound, late


@pytest.mark.parametrize(
    "delay", [0.25, 0.5, 0.12], ids=["5-samples", "10-samples", "between-samples"]
)
def test_neighbour_delay_reports_the_state_of_delay_seconds_ago(
    make_scenario: Callable[..., Any], delay: float
) -> None:
    r = _neighbour_run(make_scenario, SensorFaults(delay=delay))
    _assert_finite(r)
    # A delay that is not a whole number of sample periods is rounded up to one: the newest
    # sample at least `delay` old (0.12 s at 20 Hz: 3 samples, 0.15 s).
    m = math.ceil(delay * RATE - 1e-9)
    for meas, true in ((r.d_meas, r.d), (r.beta_meas, r.beta), (r.gamma_meas, r.gamma)):
        assert np.array_equal(meas[m:], true[:-m])
        # Before the first sample is `delay` old the sensor reports the first sample.
        assert np.array_equal(meas[:m], np.broadcast_to(true[0], meas[:m].shape))
    # Bounded (measured at most 0.55 m, the start error) and converged by the end.
    err = _position_error(r)
    assert err.max() < 0.6 and err[-1].max() < 0.01, (err.max(), err[-1])


def test_neighbour_delay_delays_the_target_found_event(make_scenario: Callable[..., Any]) -> None:
    """A target coming into range is reported found `delay` seconds late."""
    # The follower starts 1.53 m from the leader, out of its 1 m range: it has never seen its
    # target, so it stands still (the same in both runs) until the leader, driving past 0.3 m to
    # its side, comes into range at t = 5.5 s.
    runs = {
        delay: fctl.simulate(
            make_scenario(
                [(0.0, 0.0, 0.0), (1.5, 0.3, 0.0)],
                {"serial": {}},
                reference=(0.1, 0.0),
                duration=6.2,
                control_rate=RATE,
                neighbour={"range": 1.0, "faults": SensorFaults(delay=delay)},
            )
        )
        for delay in (0.0, 0.5)
    }
    for r in runs.values():
        _assert_finite(r)
    assert _events_at(runs[0.0], "target_lost") == _events_at(runs[0.5], "target_lost") == [(0, 2)]
    assert _events_at(runs[0.0], "target_found") == [(110, 2)]
    assert _events_at(runs[0.5], "target_found") == [(120, 2)]


# ---- the obstacle sensor ----------------------------------------------------------------------


@dataclass
class ObstacleRun:
    results: Results
    t: NDArray[np.float64]  # (S,) sample times
    ranges: NDArray[np.float64]  # (S, N, R)
    hit: NDArray[np.bool_]  # (S, N, R)


@contextmanager
def _recording_obstacle_readings() -> Iterator[list[tuple[float, Any]]]:
    """Record the obstacle reading of every tick that sampled the fan, unchanged, whichever way
    the kernel sampled it (its model's ``update``, or the twins' sample of both sensors)."""
    samples: list[tuple[float, Any]] = []
    original = TickKernel.sense

    def sense(self: TickKernel, t: float, poses: Any, request: Any, hits: Any) -> None:
        original(self, t, poses, request, hits)
        if request is not None and request.cast_obstacle and hits is not None:
            samples.append((t, self.obstacle.reading))

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(TickKernel, "sense", sense)
        yield samples


def _obstacle_run(
    make_scenario: Callable[..., Any], faults: SensorFaults, terms: dict[str, Any] | None = None
) -> ObstacleRun:
    sc = make_scenario(
        OB_POSES,
        terms or {"serial": {}},
        reference=(0.3, 0.0),
        duration=OB_DURATION,
        control_rate=RATE,
        world=SLANT,
        obstacle={**OB_SENSOR, "faults": faults},
    )
    with _recording_obstacle_readings() as samples:
        r = fctl.simulate(sc)
    return ObstacleRun(
        results=r,
        t=np.array([t for t, _ in samples]),
        ranges=np.stack([s.ranges.copy() for _, s in samples]),
        hit=np.stack([s.hit.copy() for _, s in samples]),
    )


@pytest.fixture(scope="module")
def clean_obstacle(make_scenario: Callable[..., Any]) -> ObstacleRun:
    run = _obstacle_run(make_scenario, SensorFaults())
    # The oracle needs hits, and ranges that change as the team drives on.
    assert run.hit.mean() > 0.2 and np.ptp(np.where(run.hit, run.ranges, 0.0), axis=0).max() > 0.1
    return run


def _same_course(run: ObstacleRun, clean: ObstacleRun) -> None:
    """Without avoidance the obstacle reading steers nobody: both runs drive the same poses."""
    assert np.array_equal(run.results.poses, clean.results.poses)
    assert np.array_equal(run.t, clean.t)
    _assert_finite(run.results)


@pytest.mark.parametrize("p", [0.1, 0.5], ids=["p0.1", "p0.5"])
def test_obstacle_dropout_removes_hits_at_the_configured_rate(
    make_scenario: Callable[..., Any], clean_obstacle: ObstacleRun, p: float
) -> None:
    run = _obstacle_run(make_scenario, SensorFaults(dropout=p))
    _same_course(run, clean_obstacle)
    assert not (run.hit & ~clean_obstacle.hit).any()  # no phantom hits
    kept = run.hit[clean_obstacle.hit]
    assert abs((1.0 - kept.mean()) - p) < _binomial_tolerance(p, kept.size), kept.mean()
    # A dropped ray reports the sensor's range, as if nothing were there; kept rays are exact.
    assert np.all(run.ranges[~run.hit] == OB_SENSOR["range"])
    assert np.array_equal(run.ranges[run.hit], clean_obstacle.ranges[run.hit])


@pytest.mark.parametrize("window", [(2.0, 5.0), (0.0, 1.5)], ids=["mid-run", "from-start"])
def test_obstacle_stuck_freezes_ranges_and_hits(
    make_scenario: Callable[..., Any], clean_obstacle: ObstacleRun, window: tuple[float, float]
) -> None:
    run = _obstacle_run(make_scenario, SensorFaults(stuck=window))
    _same_course(run, clean_obstacle)
    c = clean_obstacle
    inside = (run.t >= window[0] - 1e-9) & (run.t < window[1] - 1e-9)
    first = int(np.flatnonzero(inside)[0])
    assert np.array_equal(
        run.ranges[inside], np.broadcast_to(c.ranges[first], run.ranges[inside].shape)
    )
    assert np.array_equal(run.hit[inside], np.broadcast_to(c.hit[first], run.hit[inside].shape))
    assert np.array_equal(run.ranges[~inside], c.ranges[~inside])
    # The fault really hid a change: the clean ranges moved in the window.
    assert np.ptp(c.ranges[inside], axis=0).max() > 0.05


@pytest.mark.parametrize(
    ("prob", "size"), [(0.1, 0.2), (0.3, 0.05)], ids=["rare-large", "frequent-small"]
)
def test_obstacle_spikes_are_outliers_of_the_configured_size(
    make_scenario: Callable[..., Any], clean_obstacle: ObstacleRun, prob: float, size: float
) -> None:
    run = _obstacle_run(make_scenario, SensorFaults(spike_prob=prob, spike_size=size))
    _same_course(run, clean_obstacle)
    c = clean_obstacle
    assert np.array_equal(run.hit, c.hit)  # spikes move hits, never make or remove one
    diff = (run.ranges - c.ranges)[c.hit]
    spiked = np.abs(diff) > 1e-12
    # +-size, unless the range was clipped to what the sensor can report.
    low, high = RADIUS + START_MARGIN, OB_SENSOR["range"]
    at_limit = np.isclose(run.ranges[c.hit], low) | np.isclose(run.ranges[c.hit], high)
    assert np.all(np.isclose(np.abs(diff[spiked]), size, atol=1e-9) | at_limit[spiked])
    assert (diff > 0).any() and (diff < 0).any()
    assert abs(spiked.mean() - prob) < _binomial_tolerance(prob, spiked.size), spiked.mean()
    # Rays that hit nothing stay at the range: spikes are not phantom obstacles.
    assert np.all(run.ranges[~c.hit] == high)


@pytest.mark.parametrize("delay", [0.25, 0.5], ids=["5-samples", "10-samples"])
def test_obstacle_delay_reports_the_fan_of_delay_seconds_ago(
    make_scenario: Callable[..., Any], clean_obstacle: ObstacleRun, delay: float
) -> None:
    run = _obstacle_run(make_scenario, SensorFaults(delay=delay))
    _same_course(run, clean_obstacle)
    c = clean_obstacle
    m = math.ceil(delay * RATE - 1e-9)
    assert np.array_equal(run.ranges[m:], c.ranges[:-m]) and np.array_equal(run.hit[m:], c.hit[:-m])
    assert np.array_equal(run.ranges[:m], np.broadcast_to(c.ranges[0], run.ranges[:m].shape))


OBSTACLE_FAULTS = {
    "dropout": SensorFaults(dropout=0.5),
    "stuck": SensorFaults(stuck=(1.0, 4.0)),
    "spikes": SensorFaults(spike_prob=0.2, spike_size=0.4),
    "delay": SensorFaults(delay=0.5),
    "all": SensorFaults(dropout=0.3, stuck=(2.0, 3.0), spike_prob=0.1, spike_size=0.3, delay=0.2),
}


@pytest.mark.parametrize("name", list(OBSTACLE_FAULTS), ids=list(OBSTACLE_FAULTS))
def test_avoidance_with_a_faulty_obstacle_sensor_stays_bounded(
    make_scenario: Callable[..., Any], name: str
) -> None:
    """With the avoidance term on, the faulty readings steer: still finite, clear, bounded."""
    run = _obstacle_run(make_scenario, OBSTACLE_FAULTS[name], {"serial": {}, "avoid": {}})
    r = run.results
    _assert_finite(r)
    assert r.summary["collisions"] == 0
    # Measured: 0.46 m or more from the wall; formation error at most 0.77 m, as without faults
    # (0.76 m: avoidance, blended in with alpha_s = 0.5, holds the followers off their set-points).
    assert r.summary["min_obstacle_distance"] > 0.3
    assert _position_error(r).max() < 1.0, _position_error(r).max()


# ---- the same faults written in a mission -----------------------------------------------------

MISSION_HEAD = """\
robot ideal
dynamics kinematic
duration 2s
team 2 column
serial
"""

# section, what the mission writes, what the Python API sets
FAULT_TEXTS = {
    "neighbour-dropout": ("neighbour", "dropout=0.2", SensorFaults(dropout=0.2)),
    "neighbour-stuck": ("neighbour", "stuck=2s..5s", SensorFaults(stuck=(2.0, 5.0))),
    "neighbour-spikes": (
        "neighbour",
        "spike_prob=0.05 spike_size=0.3",
        SensorFaults(spike_prob=0.05, spike_size=0.3),
    ),
    "neighbour-delay": ("neighbour", "delay=250ms", SensorFaults(delay=0.25)),
    "obstacle-dropout": ("obstacle", "dropout=0.5", SensorFaults(dropout=0.5)),
    "obstacle-stuck": ("obstacle", "stuck=1min..61s", SensorFaults(stuck=(60.0, 61.0))),
    "obstacle-spikes": (
        "obstacle",
        "spike_prob=0.1 spike_size=0.2",
        SensorFaults(spike_prob=0.1, spike_size=0.2),
    ),
    "obstacle-delay": ("obstacle", "delay=0.5s", SensorFaults(delay=0.5)),
}


@pytest.mark.parametrize("case", list(FAULT_TEXTS), ids=list(FAULT_TEXTS))
def test_mission_text_sets_the_faults_the_python_api_sets(case: str) -> None:
    section, text, expected = FAULT_TEXTS[case]
    sc = compile_text(MISSION_HEAD + f"{section} {text}\n").scenario
    other = "obstacle" if section == "neighbour" else "neighbour"
    assert getattr(sc, section).faults == expected
    assert getattr(sc, other).faults == SensorFaults()  # a section's faults stay in it


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("neighbour dropout=1.5", "between 0 and 1"),
        ("obstacle spike_prob=-0.1", "between 0 and 1"),
        ("neighbour delay=-1s", "zero or positive"),
        ("obstacle stuck=5s..2s", "ends before it starts"),
        ("neighbour spike_size=3deg", "pure number"),
    ],
    ids=[
        "dropout-over-1",
        "negative-spike-prob",
        "negative-delay",
        "reversed-window",
        "spike-unit",
    ],
)
def test_mission_text_refuses_impossible_faults(text: str, message: str) -> None:
    with pytest.raises(FctlError, match=message):
        compile_text(MISSION_HEAD + text + "\n")


@pytest.mark.parametrize(
    "faults",
    [
        SensorFaults(dropout=float("nan")),
        SensorFaults(dropout=1.5),
        SensorFaults(spike_prob=-0.1, spike_size=0.2),
        SensorFaults(delay=-1.0),
        SensorFaults(stuck=(5.0, 2.0)),
    ],
    ids=[
        "nan-dropout",
        "dropout-over-1",
        "negative-spike-prob",
        "negative-delay",
        "reversed-window",
    ],
)
def test_python_api_refuses_the_faults_the_language_refuses(
    make_scenario: Callable[..., Any], faults: SensorFaults
) -> None:
    sc = make_scenario(NB_POSES[:2], {"serial": {}}, neighbour={"faults": faults})
    with pytest.raises(FctlError):
        sc.validate()


SLANT_YAML = "name: slant\nwalls:\n  - {start: [-3.0, -0.5], end: [12.0, -2.0]}\n"
FAULTY_MISSION = """\
mission faults_by_text
world "slant.yaml"
robot ideal
dynamics kinematic
duration 8s
seed 3
team at (0, 0, 0deg), (-0.8, 0, 0deg), (-1.6, 0, 0deg)
leader v=0.3 omega=0
neighbour range=100 fov=360deg spike_prob=0.05 spike_size=0.3 dropout=0.1
obstacle rays=16 fov=180deg range=1.5 stuck=2s..5s
serial d0=0.8 beta0=0 k=0.5
"""


def _trajectory(path: Path) -> list[dict[str, Any]]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        for key, text in row.items():
            if key != "mode":
                row[key] = float(text)
    return rows


def test_faults_from_mission_text_act_in_the_run_directory(tmp_path: Path) -> None:
    (tmp_path / "slant.yaml").write_text(SLANT_YAML)
    compiled = compile_text(FAULTY_MISSION, "faults.mission", base_dir=tmp_path)
    out = tmp_path / "run"
    fctl.simulate(compiled.scenario, out_dir=out)
    rows = _trajectory(out / "trajectory.csv")
    values = [v for row in rows for k, v in row.items() if k != "mode"]
    assert values and all(math.isfinite(v) for v in values)
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is True

    followers = [r for r in rows if r["robot"] > 1]
    # Neighbour spikes: a sample that is not lost reads the truth, or the truth +-0.3 m.
    diff = np.array([r["d_meas"] - r["d"] for r in followers if r["lost"] == 0.0])
    spiked = np.abs(diff) > 1e-9
    assert spiked.any() and np.allclose(np.abs(diff[spiked]), 0.3, atol=1e-9)
    # Neighbour dropout: every rise of the logged lost flag is a target_lost event.
    rises = 0
    for robot in (2.0, 3.0):
        lost = [r["lost"] for r in rows if r["robot"] == robot]
        rises += sum(1 for a, b in zip([0.0, *lost], lost, strict=False) if b > a)
    assert rises > 0
    assert rises == sum(e["kind"] == "target_lost" for e in events) == summary["lost_count"]
    # Obstacle stuck: each robot's nearest range stands still from 2 s to 5 s, moves after.
    for robot in (1.0, 2.0, 3.0):
        mine = [r for r in rows if r["robot"] == robot]
        stuck = {r["obstacle"] for r in mine if 2.0 <= r["t"] < 5.0 - 1e-9}
        later = {r["obstacle"] for r in mine if r["t"] >= 5.0 - 1e-9}
        assert len(stuck) == 1 and len(later) > 10, (robot, stuck)


# ---- determinism ------------------------------------------------------------------------------

EVERY_FAULT = SensorFaults(
    dropout=0.1, stuck=(2.0, 3.0), spike_prob=0.05, spike_size=0.2, delay=0.1
)


def _every_fault_scenario(make_scenario: Callable[..., Any], seed: int) -> Any:
    return make_scenario(
        OB_POSES,
        {"serial": {}, "avoid": {}},
        reference=(0.3, 0.02),
        duration=OB_DURATION,
        world=SLANT,
        seed=seed,
        neighbour={"noise_d": 0.01, "noise_beta": 0.01, "faults": EVERY_FAULT},
        obstacle={**OB_SENSOR, "noise": 0.01, "faults": EVERY_FAULT},
    )


def test_every_fault_on_same_seed_same_run_bit_for_bit(
    make_scenario: Callable[..., Any], tmp_path: Path
) -> None:
    a = fctl.simulate(_every_fault_scenario(make_scenario, 5), out_dir=tmp_path / "a")
    b = fctl.simulate(_every_fault_scenario(make_scenario, 5), out_dir=tmp_path / "b")
    assert a.summary["lost_count"] > 0  # the faults did draw
    for name in (*ARRAYS, "lost", "mode"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.events == b.events
    for name in ("trajectory.csv", "events.jsonl"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    c = fctl.simulate(_every_fault_scenario(make_scenario, 6))
    assert not np.array_equal(a.lost, c.lost) and not np.array_equal(a.d_meas, c.d_meas)


def test_a_fault_on_one_sensor_leaves_the_other_sensors_draws_alone(
    make_scenario: Callable[..., Any],
) -> None:
    """Each sensor draws from its own seeded stream: obstacle faults change no neighbour sample."""
    base = _every_fault_scenario(make_scenario, 5)
    # No avoidance: the obstacle reading steers nobody, so any difference would be the draws.
    base = replace(base, automaton=make_scenario(OB_POSES, {"serial": {}}).automaton)
    plain = fctl.simulate(replace(base, obstacle=replace(base.obstacle, faults=SensorFaults())))
    faulty = fctl.simulate(base)
    assert np.array_equal(plain.d_meas, faulty.d_meas) and np.array_equal(plain.lost, faulty.lost)
