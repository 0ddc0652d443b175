"""The PyBullet side of a run: the engine's backend over PyBullet (``backend``), building the
scene (``build``), moving the robots (``dynamics``), casting rays (``rays``), the GUI (``gui``),
and ``simulate`` (``loop``). ``fctl.sim`` imports the engine; the engine never imports it.

The scenario types are in ``fctl.scenario`` (re-exported here, where the Python API first
offered them).
"""

from __future__ import annotations

from fctl.scenario import (
    ConstantReference,
    NeighbourSensor,
    ObstacleSensor,
    Scenario,
    ScheduleReference,
    SensorFaults,
    Team,
    Timing,
    WaypointReference,
    chain,
    named_profile,
    named_world,
)

__all__ = [
    "ConstantReference",
    "NeighbourSensor",
    "ObstacleSensor",
    "Scenario",
    "ScheduleReference",
    "SensorFaults",
    "Team",
    "Timing",
    "WaypointReference",
    "chain",
    "named_profile",
    "named_world",
]
