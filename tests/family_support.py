"""Teams under the formation families' laws (``consensus``, ``distance``, ``bearing``) built as
Python ``Scenario``s: a leaderless team on an interaction graph, one sensor of the kind the law
reads, and the measures their theorems are stated in."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

import fctl
from fctl.automaton.model import Mode, Term, single_mode
from fctl.registry.sensors import SensorSpec, Setting
from fctl.scenario import ConstantReference, Scenario, Team, named_profile, named_world
from fctl.scenario.links import Link, Links

DT = 1 / 20.0  # the default control rate
# Limits so large that nothing saturates: the sampled closed forms hold from the first tick.
UNLIMITED = {"v_max": 1e3, "omega_max": 1e3, "accel_max": 1e9, "alpha_max": 1e9}
# What each law reads, with the settings it needs; ranges wide enough to see the whole team.
SENSORS = {
    "consensus": SensorSpec("mocap", "relpos", {"frame": "world", "range": 100.0}),
    "distance": SensorSpec("mocap", "relpos", {"frame": "body", "range": 100.0}),
    "bearing": SensorSpec("cam", "bearing", {"frame": "world", "range": 100.0, "fov": 2 * math.pi, "line_of_sight": False}),
}


def ring(n: int) -> list[tuple[int, int]]:
    return [(i, (i + 1) % n) for i in range(n)]


def polygon(n: int, radius: float = 1.0) -> tuple[tuple[float, float], ...]:
    return tuple((radius * math.cos(2 * math.pi * i / n), radius * math.sin(2 * math.pi * i / n)) for i in range(n))


def scattered(shape: Sequence[tuple[float, float]], spread: float, seed: int) -> tuple[tuple[float, float, float], ...]:
    """Start poses: the shape's positions moved by up to ``spread`` each way, random headings."""
    rng = np.random.default_rng(seed)
    return tuple((x + float(rng.uniform(-spread, spread)), y + float(rng.uniform(-spread, spread)), float(rng.uniform(-math.pi, math.pi))) for x, y in shape)


def team(
    law: str,
    poses: Sequence[tuple[float, float, float]],
    pairs: Sequence[tuple[int, int]],
    shape: Sequence[tuple[float, float]] | None,
    *,
    k: float = 0.5,
    robot: Any = None,
    dynamics: str = "kinematic",
    duration: float = 10.0,
    leaderless: bool = True,
    link_values: dict[str, float] | None = None,
    sensor: dict[str, Setting] | None = None,
) -> Scenario:
    """A team of ``robot`` (unlimited omni robots by default) under ``law`` over ``pairs``."""
    spec = SENSORS[law]
    if sensor:
        spec = SensorSpec(spec.name, spec.kind, {**spec.settings, **sensor})
    links = Links(tuple(Link(a, b, **(link_values or {})) for a, b in pairs), tuple(shape) if shape else None)
    n = len(poses)
    return Scenario(
        world=named_world("empty"), robot=robot or named_profile("omni").with_values(**UNLIMITED),
        team=Team(poses=tuple(poses), targets=(-1,) + (0,) * (n - 1)), reference=ConstantReference(0.0, 0.0),
        automaton=single_mode(Mode("go", (Term(law, (("k", k),)),))),
        dynamics=dynamics, duration=duration, sensors=(spec,), links=links, leaderless=leaderless,  # type: ignore[arg-type]
    )  # fmt: skip


def positions(sc: Scenario) -> np.ndarray:
    """The robots' positions (T, N, 2) of a run, one row per control tick."""
    return np.asarray(fctl.simulate(sc).poses)[:, :, :2]


def distances(p: np.ndarray, pairs: Sequence[tuple[int, int]]) -> np.ndarray:
    """|p_a - p_b| of each pair, (..., len(pairs))."""
    a, b = np.array(pairs).T
    return np.linalg.norm(p[..., a, :] - p[..., b, :], axis=-1)
