"""The language's parameter tables agree with the model and the scenario dataclasses."""

from __future__ import annotations

import dataclasses

import pytest

from fctl.automaton.model import BLEND_PARAMS
from fctl.dsl.schema import BLEND_SPECS, RULES, SECTION_SPECS, law_specs
from fctl.registry import all_laws
from fctl.scenario import spec


def test_law_parameters_are_the_registrys() -> None:
    for name, law in all_laws().items():
        specs = law_specs(name)
        assert set(specs) == set(law.params), name
        for pname, p in law.params.items():
            assert (specs[pname].dim, specs[pname].rule, specs[pname].ramp) == (p.dim, p.rule, p.ramp)
    assert law_specs("no_such_law") == {}
    assert set(BLEND_SPECS) == set(BLEND_PARAMS)


@pytest.mark.parametrize(
    ("section", "cls"),
    [
        ("neighbour", spec.NeighbourSensor),
        ("obstacle", spec.ObstacleSensor),
        ("rates", spec.Timing),
        ("switching", None),
    ],
    ids=["neighbour", "obstacle", "rates", "switching"],
)
def test_every_section_setting_lands_on_a_field(section: str, cls: type | None) -> None:
    from fctl.automaton.model import HybridAutomaton

    target = cls or HybridAutomaton
    fields = {f.name for f in dataclasses.fields(target)}
    faults = {f.name for f in dataclasses.fields(spec.SensorFaults)}
    for name, s in SECTION_SPECS[section].items():
        head, _, leaf = (s.field or name).partition(".")
        assert head in fields, (section, name)
        if leaf:
            assert leaf in faults, (section, name)


def test_every_rule_is_known() -> None:
    used = {s.rule for table in SECTION_SPECS.values() for s in table.values()}
    used |= {p.rule for law in all_laws().values() for p in law.params.values()}
    assert used <= set(RULES)
