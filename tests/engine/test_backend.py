"""The engine's backend by name: a Simulation given none builds ``DEFAULT_BACKEND``, which the
engine names rather than imports (tests/test_layers.py keeps fctl.sim out of the engine)."""

from __future__ import annotations

import pytest

from fctl.choices import DYNAMICS, KINEMATIC
from fctl.engine import Simulation
from fctl.engine.backend import DEFAULT_BACKEND, StackableBackend, default_backend
from fctl.sim.backend import PyBulletBackend


def test_the_default_backend_is_pybullet() -> None:
    assert DEFAULT_BACKEND == "fctl.sim.backend:PyBulletBackend"
    backend = default_backend()
    assert type(backend) is PyBulletBackend and isinstance(backend, StackableBackend)
    assert backend.stackable is False  # nothing built yet


@pytest.mark.parametrize("dynamics", DYNAMICS)
def test_a_simulation_given_no_backend_runs_on_the_default(make_scenario, dynamics: str) -> None:
    sim = Simulation(make_scenario([(0.0, 0.0, 0.0), (-1.0, 0.0, 0.0)], dynamics=dynamics, duration=0.1))
    sim.reset()
    try:
        backend = sim._backend
        assert type(backend) is PyBulletBackend
        # Only a kinematic backend's advance is the step a stacked group takes for it.
        assert backend.stackable is (dynamics == KINEMATIC)
    finally:
        sim.close()
