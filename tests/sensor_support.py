"""Registered sensors read two ways for their tests: one ``read()`` of the registration on
constructed poses (gates and statistics, exact and fast), and whole runs through
``Simulation`` (rays cast by the backend, rates, per-robot fitting, streams).

The readings of a run are taken from the tick kernel (``sim._kernel.sensed``, the one place here
that reaches inside): ``Simulation``'s observation does not carry them yet, and this is what
a law's ``x.sensed`` and an event's ``ctx.obs.sensed`` are built from.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from fctl.automaton.model import Mode, Term, single_mode
from fctl.engine.results import Results
from fctl.engine.simulation import Simulation
from fctl.registry import get_law
from fctl.registry.sensors import Sample, SensorSetup, SensorSpec, Setting, get_sensor
from fctl.scenario import ConstantReference, Scenario, Team, named_profile
from fctl.scenario.world import World

Reading = dict[str, np.ndarray]
# Enough samples that 5 standard errors is a tight bound (about 1 % of a spread), few enough
# that a statistics test takes well under a second.
SAMPLES = 4000
SE_BOUND = 5.0


def setup_for(poses: np.ndarray, mount_x: float = 0.0, period: float = 0.05) -> SensorSetup:
    """A team of ``len(poses)`` ideal robots, each its own body id (100 + index)."""
    n = len(poses)
    radius = float(named_profile("ideal").radius)
    return SensorSetup(
        n=n, targets=np.arange(n) - 1, radius=np.full(n, radius), mount_x=np.full(n, mount_x),
        height=np.full(n, 0.1), obstacle_x=np.full(n, mount_x), obstacle_height=np.full(n, 0.1),
        bodies=100 + np.arange(n), period=period,
    )  # fmt: skip


def values(kind: str, settings: Mapping[str, Setting], n: int, per_robot: Sequence[Mapping[str, Setting]] = ()) -> dict[str, np.ndarray]:
    """Every robot's settings, (N,) each, as the engine hands them to ``read``."""
    return SensorSpec("s", kind, dict(settings), tuple(per_robot)).values(n)


def read_once(
    kind: str,
    poses: Sequence[Sequence[float]],
    settings: Mapping[str, Setting] | None = None,
    *,
    rng: np.random.Generator | None = None,
    mount_x: float = 0.0,
    previous: Mapping[str, np.ndarray] | None = None,
) -> Reading:
    """One sample of the registered ``kind`` at ``poses``. No backend casts rays here: line of
    sight is off unless ``settings`` turn it on (then every ray hits nothing); runs test it."""
    sample = _sampler(kind, poses, settings or {}, mount_x)
    return sample(rng or np.random.default_rng(0), previous)


def read_many(
    kind: str,
    poses: Sequence[Sequence[float]],
    settings: Mapping[str, Setting],
    count: int = SAMPLES,
    seed: int = 7,
) -> dict[str, np.ndarray]:
    """``count`` independent samples at the same poses from one stream, stacked: (count, ...)
    per field."""
    rng = np.random.default_rng(seed)
    sample = _sampler(kind, poses, settings, 0.0)
    got = [sample(rng, None) for _ in range(count)]
    return {k: np.stack([g[k] for g in got]) for k in got[0]}


def _sampler(kind: str, poses: Sequence[Sequence[float]], settings: Mapping[str, Setting], mount_x: float) -> Callable[[np.random.Generator, Mapping[str, np.ndarray] | None], Reading]:
    p = np.asarray(poses, dtype=float)
    setup = setup_for(p, mount_x)
    sensor = get_sensor(kind)
    no_sight = {"line_of_sight": False} if "line_of_sight" in sensor.settings else {}
    s = values(kind, {**no_sight, **settings}, len(p))
    rays = sensor.rays(setup, s, p) if sensor.rays else None
    hit = None if rays is None else np.full(len(rays[0]), -1, dtype=np.int64)
    blank = _blank(kind, len(p))

    def sample(rng: np.random.Generator, previous: Mapping[str, np.ndarray] | None) -> Reading:
        one = Sample(
            t=0.0, poses=p, hit_body=hit, hit_fraction=None if hit is None else np.ones(len(hit)),
            rng=rng, previous=previous or blank, memory={},
        )  # fmt: skip
        return {k: np.asarray(v) for k, v in sensor.read(setup, s, one).items()}

    return sample


def _blank(kind: str, n: int) -> Reading:
    fields = get_sensor(kind).fields
    return {k: np.full((n,) if f.per == "robot" else (n, n), np.nan) for k, f in fields.items()}


def assert_mean_and_spread(errors: np.ndarray, mean: float, std: float) -> None:
    """Sample mean and standard deviation of ``errors`` within ``SE_BOUND`` standard errors of
    ``mean`` and ``std`` (Gaussian: SE of the mean std / sqrt(n), of the std std / sqrt(2 n))."""
    e = np.asarray(errors, dtype=float).ravel()
    n = len(e)
    assert abs(e.mean() - mean) <= SE_BOUND * std / math.sqrt(n), (e.mean(), mean)
    assert abs(e.std(ddof=1) - std) <= SE_BOUND * std / math.sqrt(2 * n), (e.std(ddof=1), std)


def assert_fraction(hits: np.ndarray, p: float) -> None:
    """The fraction of true entries within ``SE_BOUND`` binomial standard errors of ``p``."""
    h = np.asarray(hits, dtype=bool).ravel()
    assert abs(h.mean() - p) <= SE_BOUND * math.sqrt(p * (1 - p) / len(h)), (h.mean(), p)


# ---- whole runs ------------------------------------------------------------------------------


def scenario(
    poses: Sequence[Sequence[float]],
    sensors: Sequence[SensorSpec],
    *,
    world: World | None = None,
    leader: tuple[float, float] = (0.2, 0.1),
    duration: float = 2.0,
    seed: int = 0,
) -> Scenario:
    """Ideal robots in kinematic integration, the followers in a serial chain behind a leader
    driving the constant (v, omega) ``leader``, fitted with ``sensors``."""
    n = len(poses)
    return Scenario(
        world=world or World(name="empty"), robot=named_profile("ideal"),
        team=Team(poses=tuple(tuple(map(float, p)) for p in poses), targets=tuple(range(-1, n - 1))),
        reference=ConstantReference(*leader),
        automaton=single_mode(Mode("go", (Term("serial", tuple(get_law("serial").defaults.items())),))),
        dynamics="kinematic", duration=duration, seed=seed, sensors=tuple(sensors),
    )  # fmt: skip


def run(sc: Scenario, still: bool = False) -> tuple[list[Reading], Results]:
    """Every tick's readings and the run's results; ``still``: every robot commanded (0, 0)."""
    sim = Simulation(sc, keep_arrays=True)
    sim.reset()
    readings = [_copy(sim)]
    stop = np.zeros((sc.team.size, 2)) if still else None
    while not sim.done:
        sim.step(stop)
        readings.append(_copy(sim))
    return readings, sim.close()


def read_still(poses: Sequence[Sequence[float]], sensors: Sequence[SensorSpec], world: World | None = None) -> Reading:
    """The first tick's readings of a team standing at ``poses``."""
    sc = replace(scenario(poses, sensors, world=world), duration=0.05)
    return run(sc, still=True)[0][0]


def _copy(sim: Any) -> Reading:
    return {k: np.array(v) for k, v in sim._kernel.sensed.items()}
