"""``obstacle``: the paper's ray fan, and any further fan a mission fits (``sensor front = obstacle``).

The team's fan is the engine's own (``fctl.sensing.obstacle``), set by the mission's
``obstacle ...`` section: the paper's laws read its ranges and eq. (11)'s alpha. It is declared
here so that the section's settings come from one registration (``fctl.dsl.schema.SECTION_SPECS``
is made from it). Another instance, ``sensor front = obstacle fov=90deg rays=9 range=1m``, is a
registered sensor like any other: the same model (ray geometry from the obstacle mount, range
noise, faults, the contour fit of ``fctl.sensing.contour``) on a stream of its own, read by
guards and laws under its fields (``front.nearest``) and never by the paper's laws. Its fan may
differ robot by robot (``robot 2: front rays=5``): robots that share a fan are one model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray
from fctl.registry.sensors import (
    Field,
    Sample,
    SensorSetting,
    SensorSetup,
    Settings,
    register_sensor,
)
from fctl.scenario.spec import ObstacleSensor
from fctl.sensing.faults import FAULT_SETTINGS, faults_of
from fctl.sensing.obstacle import ObstacleSensorModel

_DEFAULT = ObstacleSensor()


@dataclass(frozen=True)
class _Fan:
    """The robots (indices) sharing one fan geometry, and their model."""

    robots: NDArray[np.int64]
    model: ObstacleSensorModel


def _fans(setup: SensorSetup, s: Settings, rng: np.random.Generator) -> list[_Fan]:
    """One model per fan (rays, field of view, whether robots count), in robot order of first
    appearance, each robot with its own range, noise and faults."""
    keys = [(int(s["rays"][i]), float(s["fov"][i]), bool(s["ignore_robots"][i])) for i in range(setup.n)]
    fans = []
    for key in dict.fromkeys(keys):
        robots = np.array([i for i, k in enumerate(keys) if k == key], dtype=np.int64)
        own = [_spec(s, int(i)) for i in robots]
        model = ObstacleSensorModel(
            own[0], len(robots), setup.radius[robots], setup.obstacle_height[robots], rng,
            mount_x=setup.obstacle_x[robots], specs=own,
        )  # fmt: skip
        fans.append(_Fan(robots, model))
    return fans


def _spec(s: Settings, robot: int) -> ObstacleSensor:
    return ObstacleSensor(
        rays=int(s["rays"][robot]), fov=float(s["fov"][robot]), range=float(s["range"][robot]),
        noise=float(s["noise"][robot]), ignore_robots=bool(s["ignore_robots"][robot]), faults=faults_of(s, robot),
    )  # fmt: skip


def rays(setup: SensorSetup, s: Settings, poses: FloatArray) -> tuple[FloatArray, FloatArray]:
    # The geometry only: a model built here draws nothing, so its generator is never used.
    fans = _fans(setup, s, np.random.default_rng(0))
    cast = [f.model.rays(poses[f.robots]) for f in fans]
    return np.concatenate([c[0] for c in cast]), np.concatenate([c[1] for c in cast])


def read(setup: SensorSetup, s: Settings, sample: Sample) -> Mapping[str, np.ndarray]:
    # The models keep the faults' state (a stuck sample, the delay line) between samples.
    fans: list[_Fan] | None = sample.memory.get("fans")
    if fans is None:
        fans = sample.memory["fans"] = _fans(setup, s, sample.rng)
    out = {name: np.full(setup.n, np.nan) for name in ("nearest", "alpha", "hits")}
    if sample.hit_body is None or sample.hit_fraction is None:
        return out
    start = 0
    for fan in fans:
        count = fan.model.ray_count
        got = fan.model.update(sample.t, sample.hit_body[start : start + count], sample.hit_fraction[start : start + count], setup.bodies)
        start += count
        out["nearest"][fan.robots] = np.where(np.isfinite(got.nearest), got.nearest, np.nan)
        out["alpha"][fan.robots] = np.where(got.seen, got.alpha, np.nan)
        out["hits"][fan.robots] = got.hit.sum(axis=1)
    off = ~np.asarray(s["enabled"], dtype=bool)
    return {name: np.where(off, np.nan, value) for name, value in out.items()}


register_sensor(
    "obstacle",
    read=read,
    rays=rays,
    section=True,
    settings={
        "rays": SensorSetting(_DEFAULT.rays, rule="rays", integer=True, doc="number of range rays"),
        "fov": SensorSetting(_DEFAULT.fov, "angle", "fov", doc="angle the rays span, centred on the heading"),
        "range": SensorSetting(_DEFAULT.range, "length", "positive", doc="ray length"),
        "noise": SensorSetting(_DEFAULT.noise, "length", "nonnegative", doc="standard deviation of range noise"),
        # None: every control tick (Scenario.obstacle_rate resolves it; an instance's FittedSensor).
        "rate": SensorSetting(_DEFAULT.rate, "rate", "rate", doc="samples per second"),
        "ignore_robots": SensorSetting(_DEFAULT.ignore_robots, doc="hits on robots do not count as obstacles"),
        "enabled": SensorSetting(_DEFAULT.enabled, doc="the sensor is on"),
        **FAULT_SETTINGS,
    },
    fields={
        "nearest": Field("length", doc="the nearest hit's distance from the mount (NaN: no hit)"),
        "alpha": Field("angle", doc="eq. (11)'s angle of the contour in sight, in [0, 2 pi) (NaN: none)"),
        "hits": Field(doc="how many rays hit an obstacle this sample"),
    },
    doc="a fan of range rays from the obstacle mount, its contour's alpha (eq. (11)); the team's own fan is its section",
)  # fmt: skip
