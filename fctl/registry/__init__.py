"""Registries of the names a mission may use: control laws (and guard events).

A law is registered once, under a unique name, with everything the language and the engine
need to know about it (parameters with units and ranges, the term of eq. (12) it plays, its
set-point, the measurements it reads). The paper's laws are registered by
``fctl.controllers`` exactly as a user's law is, so nothing downstream special-cases them::

    from fctl.registry import Param, register_law

    @register_law("pursuit", slot="serial", params={"gain": Param(1.0, rule="positive")})
    def pursuit(x, p):
        return p["gain"] * x.d * np.cos(x.beta), p["gain"] * x.beta
"""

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
    "Law",
    "LawInputs",
    "NeighbourList",
    "Param",
    "RegistryError",
    "all_laws",
    "get_law",
    "law_names",
    "register_law",
]
