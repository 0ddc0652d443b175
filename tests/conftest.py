"""Fixtures shared by every test folder: scenarios built in code, with perfect sensing by default.

``make_scenario`` is the one way tests build a ``Scenario`` from Python; its defaults are the
setting in which the paper states its results: the ``ideal`` robot profile (limits never bind),
a neighbour sensor that sees everything exactly (no noise, no bias, full circle, unlimited range;
line of sight stays on, so occlusion by obstacles still works), no obstacle sensor, an empty world
and kinematic dynamics. Tests override what they are about.

Typical use::

    def test_something(make_scenario):
        sc = make_scenario(
            poses=[(0, 0, 0), (-1, 0.2, 0)],
            terms={"serial": {"k": 1.0}},
            reference=(0.1, 0.0),
            duration=20.0,
        )
        results = fctl.simulate(sc)
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from hypothesis import settings
from run_dirs import WORLD, write_run

from fctl.automaton.model import HybridAutomaton, Mode, Term, single_mode
from fctl.registry import get_law
from fctl.scenario.spec import (
    ConstantReference,
    NeighbourSensor,
    ObstacleSensor,
    Scenario,
    ScheduleReference,
    Team,
    Timing,
    WaypointReference,
    chain,
)

# Far beyond any distance in a test scene, finite because range must be a positive number.
UNLIMITED_RANGE = 1.0e3

PERFECT_NEIGHBOUR = NeighbourSensor(
    range=UNLIMITED_RANGE,
    fov=2.0 * math.pi,
    noise_d=0.0,
    noise_beta=0.0,
    noise_gamma=0.0,
    bias_d=0.0,
    bias_beta=0.0,
)
NO_OBSTACLE_SENSOR = ObstacleSensor(enabled=False)


# Property tests draw the same examples on every run ("ci", the default: a derandomised search,
# so CI cannot pass or fail by chance). A randomised search for new counterexamples is a separate
# command, repeated as long as wanted (docs/reliability.md, "Property tests"): every run draws
# new examples. Any example it finds is added to its test as an explicit @example.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("search", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("FCTL_HYPOTHESIS", "ci"))


def term(behaviour: str, **params: float) -> Term:
    """A behaviour term with every parameter present: the defaults, overridden by ``params``."""
    defaults = get_law(behaviour).defaults
    unknown = set(params) - set(defaults)
    if unknown:
        raise KeyError(f"{behaviour} has no parameter(s) {sorted(unknown)}")
    return Term(behaviour, tuple((k, float(params.get(k, v))) for k, v in defaults.items()))


def _profile(name: str) -> Any:
    from fctl.sim import named_profile

    return named_profile(name)


def empty_world() -> Any:
    from fctl.scenario.world import World

    return World(name="empty")


Reference = ConstantReference | ScheduleReference | WaypointReference


def build_scenario(
    poses: Sequence[Sequence[float]],
    terms: Mapping[str, Mapping[str, float]] | Sequence[Term] = (),
    *,
    automaton: HybridAutomaton | None = None,
    targets: Sequence[int] | None = None,
    reference: Reference | tuple[float, float] = (0.1, 0.0),
    dynamics: str = "kinematic",
    duration: float = 30.0,
    control_rate: float = 20.0,
    physics_rate: float = Timing.physics_rate,
    log_rate: float | None = None,
    profile: str | Any = "ideal",
    world: Any = None,
    neighbour: NeighbourSensor | Mapping[str, Any] | None = None,
    obstacle: ObstacleSensor | Mapping[str, Any] | None = None,
    seed: int = 0,
    collisions: str | None = None,
    leader_avoids: bool = False,
    alpha_s: float = 0.5,
    beta_a: float = 0.5,
    name: str = "test",
) -> Scenario:
    """A scenario with the test defaults described in the module docstring.

    ``terms`` make a one-mode automaton (mode "test"): a mapping behaviour -> parameters
    (``{"serial": {"k": 1.0}}``, defaults for the rest) or ``Term`` values; pass ``automaton``
    instead for more modes.
    ``reference`` is a reference object or a constant (v, omega). Sensor rates follow the
    control rate unless the sensor given says otherwise. ``neighbour`` as a mapping changes those
    fields of the perfect sensor (``{"bias_beta": 0.1}``); ``obstacle`` as a mapping builds an
    enabled ``ObstacleSensor`` from them.
    """
    if automaton is None:
        if isinstance(terms, Mapping):
            terms = [term(b, **params) for b, params in terms.items()]
        automaton = single_mode(Mode("test", tuple(terms), alpha_s=alpha_s, beta_a=beta_a))
    if isinstance(reference, tuple):
        reference = ConstantReference(float(reference[0]), float(reference[1]))
    if isinstance(neighbour, NeighbourSensor):
        nb = neighbour
    else:
        nb = replace(PERFECT_NEIGHBOUR, **{"rate": control_rate, **(neighbour or {})})
    if isinstance(obstacle, ObstacleSensor):
        ob = obstacle
    elif obstacle is None:
        ob = replace(NO_OBSTACLE_SENSOR, rate=control_rate)
    else:
        ob = ObstacleSensor(**{"rate": control_rate, **obstacle})
    team_poses = tuple(tuple(float(c) for c in pose) for pose in poses)
    return Scenario(
        world=empty_world() if world is None else world,
        robot=_profile(profile) if isinstance(profile, str) else profile,
        team=Team(
            poses=team_poses, targets=tuple(chain(len(team_poses)) if targets is None else targets)
        ),
        reference=reference,
        automaton=automaton,
        neighbour=nb,
        obstacle=ob,
        duration=duration,
        seed=seed,
        dynamics=dynamics,  # type: ignore[arg-type]
        collisions=collisions,  # type: ignore[arg-type]
        timing=Timing(
            control_rate=control_rate,
            physics_rate=physics_rate,
            log_rate=control_rate if log_rate is None else log_rate,
        ),
        leader_avoids=leader_avoids,
        name=name,
    )


@pytest.fixture(scope="session")
def make_scenario() -> Callable[..., Scenario]:
    """``build_scenario`` as a fixture (see its docstring); session-scoped, so module-scoped
    fixtures that cache runs can use it."""
    return build_scenario


@pytest.fixture
def forget_user_code() -> Any:
    """Unregister what user code registered during the test (registries are per process)."""
    from fctl.dsl.uses import forget_user_code as forget

    forget()
    yield
    forget()


# ---- hand-written run directories (tests/run_dirs.py), for the readers and the figures ----


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    """The tiny run without a world (no obstacles)."""
    return write_run(tmp_path / "tiny")


@pytest.fixture
def world_run_dir(tmp_path: Path) -> Path:
    """The tiny run in a world with a wall, a box and a cylinder, recorded as World.to_dict()."""
    from fctl.scenario.world import World

    return write_run(tmp_path / "walled", world=World.from_dict(WORLD).to_dict())
