"""``simulate(scenario)``: a whole run, as a loop over ``fctl.engine.Simulation``.

Kept for the Python API and the callers that want one call: it runs the scenario to its
duration (or until interrupted), optionally streaming the run directory (docs/architecture.md).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from fctl.choices import PYBULLET
from fctl.engine.observers import Observer, ProgressObserver
from fctl.engine.results import Interrupted, Results
from fctl.engine.simulation import Simulation
from fctl.engine.summary import scene_description
from fctl.errors import FctlError
from fctl.scenario.spec import Scenario

__all__ = ["Interrupted", "Results", "scene_description", "simulate"]


def simulate(
    scenario: Scenario,
    out_dir: Path | None = None,
    keep_arrays: bool = True,
    progress: Callable[[float, float], None] | None = None,
    extra_summary: dict[str, Any] | None = None,
    gui: Any = None,
    observers: Iterable[Observer] = (),
) -> Results:
    """Run a scenario to its duration (or until interrupted) and return its results."""
    watchers = list(observers)
    if progress is not None:
        watchers.append(ProgressObserver(progress))
    backend = None
    if gui is not None:
        from fctl.sim.backend import PyBulletBackend

        if scenario.simulator != PYBULLET:
            raise FctlError(f"the GUI shows PyBullet's world: run {scenario.name!r} with --simulator pybullet to watch it")

        backend = PyBulletBackend(connect=gui.connect)
        watchers.append(gui.observer())
    sim = Simulation(
        scenario,
        out_dir=out_dir,
        observers=watchers,
        keep_arrays=keep_arrays,
        backend=backend,
        extra_summary=extra_summary,
    )
    return sim.run()
