"""Registries of the names a mission may use: control laws and guard events.

A law is registered once, under a unique name, with everything the language and the engine
need to know about it (parameters with units and ranges, the term of eq. (12) it plays, its
set-point, the measurements it reads). An event likewise (its syntax, its numbers, how each
robot's boolean is computed, its text and logged values). The paper's laws are registered by
``fctl.controllers`` and today's events by ``fctl.events`` exactly as a user's are, so nothing
downstream special-cases them; a mission loads a user's with ``use "file.py"``::

    from fctl.registry import Param, register_law

    @register_law("pursuit", slot="serial", params={"gain": Param(1.0, rule="positive")})
    def pursuit(x, p):
        return p["gain"] * x.d * np.cos(x.beta), p["gain"] * x.beta
"""

from fctl.registry.events import (
    Arg,
    CompileContext,
    EventContext,
    EventType,
    all_events,
    event_names,
    get_event,
    register_event,
)
from fctl.registry.laws import (
    Law,
    LawInputs,
    NeighbourList,
    Param,
    RegistryError,
    all_laws,
    get_law,
    law_names,
    register_law,
)

__all__ = [
    "Arg",
    "CompileContext",
    "EventContext",
    "EventType",
    "Law",
    "LawInputs",
    "NeighbourList",
    "Param",
    "RegistryError",
    "all_events",
    "all_laws",
    "event_names",
    "get_event",
    "get_law",
    "law_names",
    "register_event",
    "register_law",
]
