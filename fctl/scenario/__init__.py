"""What a run is made of, as data: ``Scenario``, its team, leader reference, sensors, timing,
and the world and robot profile loaded from YAML. No simulator here: the language compiles
into these types, the engine runs them.

Typical use from Python::

    from fctl.scenario import Scenario, Team, ConstantReference, named_world, named_profile
    from fctl.automaton.model import Mode, Term, single_mode
    sc = Scenario(world=named_world("empty"), robot=named_profile("ideal"),
                  team=Team(poses=((0, 0, 0), (-1, 0.3, 0)), targets=(-1, 0)),
                  reference=ConstantReference(0.1, 0.0),
                  automaton=single_mode(Mode("follow", (Term("serial", (("k", 1.0),)),))),
                  dynamics="kinematic", duration=20.0)
    results = fctl.simulate(sc)          # results.poses (T, N, 3), results.d, ...
"""

from __future__ import annotations

from typing import Any

from fctl.scenario.spec import (
    ConstantReference,
    NeighbourSensor,
    ObstacleSensor,
    Scenario,
    ScheduleReference,
    SensorFaults,
    Team,
    TimeReference,
    Timing,
    WaypointReference,
    chain,
)


def named_world(name: str) -> Any:
    """A shipped world by name (``worlds/<name>.yaml``)."""
    from fctl.paths import resolve_reference
    from fctl.scenario.world import load_world

    return load_world(resolve_reference(name, "worlds", None))


def named_profile(name: str) -> Any:
    """A shipped robot profile by name (``robots/<name>.yaml``)."""
    from fctl.paths import resolve_reference
    from fctl.scenario.robot import load_profile

    return load_profile(resolve_reference(name, "robots", None))


__all__ = [
    "ConstantReference",
    "NeighbourSensor",
    "ObstacleSensor",
    "Scenario",
    "ScheduleReference",
    "TimeReference",
    "SensorFaults",
    "Team",
    "Timing",
    "WaypointReference",
    "chain",
    "named_profile",
    "named_world",
]
