"""The language's parameter tables agree with the model and the scenario dataclasses."""

from __future__ import annotations

import dataclasses

import pytest

from fctl.automaton.model import BEHAVIOUR_PARAMS, BLEND_PARAMS
from fctl.dsl.schema import BEHAVIOUR_SPECS, BLEND_SPECS, RULES, SECTION_SPECS
from fctl.sim import spec


def test_behaviour_parameters_are_the_models() -> None:
    assert {b: set(p) for b, p in BEHAVIOUR_SPECS.items()} == {
        b: set(p) for b, p in BEHAVIOUR_PARAMS.items()
    }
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
    used |= {s.rule for table in BEHAVIOUR_SPECS.values() for s in table.values()}
    assert used <= set(RULES)
