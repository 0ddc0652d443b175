"""The neighbour and obstacle sections' settings are their sensors' registrations
(fctl.sensors.neighbour, fctl.sensors.obstacle): SECTION_SPECS made from them is, entry for
entry and in order, the table the language had before they were registered."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import pytest

from fctl.dsl.schema import SECTION_SPECS, Spec, sensor_specs
from fctl.registry.sensors import get_sensor
from fctl.scenario import spec

# The table as fctl.dsl.schema wrote it by hand (commit 7d0fcff), frozen: the reference.
FROZEN: Mapping[str, Mapping[str, Spec]] = {
    "neighbour": {
        'range': Spec(dim='length', rule='positive', doc='how far the target is seen'),
        'fov': Spec(dim='angle', rule='fov', doc='field of view, centred on the heading'),
        'noise_d': Spec(dim='length', rule='nonnegative', doc='standard deviation of distance noise'),
        'noise_beta': Spec(dim='angle', rule='nonnegative', doc='standard deviation of bearing noise'),
        'noise_gamma': Spec(dim='angle', rule='nonnegative', doc='standard deviation of heading-difference noise'),
        'bias_d': Spec(dim='length', doc='constant distance error'),
        'bias_beta': Spec(dim='angle', doc='constant bearing error'),
        'rate': Spec(dim='rate', rule='rate', doc='samples per second'),
        'line_of_sight': Spec(kind='bool', doc='obstacles hide the target'),
        'lost': Spec(kind='choice', choices=('hold', 'stop'), field='lost_policy', doc='what a follower does while its target is lost'),
        'lost_speed': Spec(rule='fraction', field='lost_speed_factor', doc='speed factor while holding a lost target'),
        'comm_delay': Spec(dim='time', rule='nonnegative', doc="age of the target's communicated (v, omega)"),
        'dropout': Spec(rule='fraction', field='faults.dropout', doc='probability that a sample is lost'),
        'stuck': Spec(kind='interval', dim='time', rule='nonnegative', field='faults.stuck', doc='time window in which the sensor repeats one sample'),
        'outage': Spec(kind='interval', dim='time', rule='nonnegative', field='faults.outage', doc='time window in which every sample is lost (the sensor fails)'),
        'spike_prob': Spec(rule='fraction', field='faults.spike_prob', doc='probability of an outlier sample'),
        'spike_size': Spec(rule='nonnegative', field='faults.spike_size', doc='outlier size (m for distances, rad for bearings)'),
        'delay': Spec(dim='time', rule='nonnegative', field='faults.delay', doc='age of each measurement'),
    },
    "obstacle": {
        'rays': Spec(kind='integer', rule='rays', doc='number of range rays'),
        'fov': Spec(dim='angle', rule='fov', doc='angle the rays span, centred on the heading'),
        'range': Spec(dim='length', rule='positive', doc='ray length'),
        'noise': Spec(dim='length', rule='nonnegative', doc='standard deviation of range noise'),
        'rate': Spec(dim='rate', rule='rate', doc='samples per second'),
        'ignore_robots': Spec(kind='bool', doc='hits on robots do not count as obstacles'),
        'enabled': Spec(kind='bool', doc='the sensor is on'),
        'dropout': Spec(rule='fraction', field='faults.dropout', doc='probability that a sample is lost'),
        'stuck': Spec(kind='interval', dim='time', rule='nonnegative', field='faults.stuck', doc='time window in which the sensor repeats one sample'),
        'outage': Spec(kind='interval', dim='time', rule='nonnegative', field='faults.outage', doc='time window in which every sample is lost (the sensor fails)'),
        'spike_prob': Spec(rule='fraction', field='faults.spike_prob', doc='probability of an outlier sample'),
        'spike_size': Spec(rule='nonnegative', field='faults.spike_size', doc='outlier size (m for distances, rad for bearings)'),
        'delay': Spec(dim='time', rule='nonnegative', field='faults.delay', doc='age of each measurement'),
    },
}


@pytest.mark.parametrize("section", list(FROZEN), ids=list(FROZEN))
def test_the_generated_section_is_the_frozen_table_in_its_order(section: str) -> None:
    assert list(SECTION_SPECS[section].items()) == list(FROZEN[section].items())


@pytest.mark.parametrize(
    ("section", "cls"), [("neighbour", spec.NeighbourSensor), ("obstacle", spec.ObstacleSensor)], ids=["neighbour", "obstacle"]
)
def test_each_declared_default_is_the_scenario_dataclass_default(section: str, cls: type) -> None:
    team = dataclasses.asdict(cls())
    for name, s in get_sensor(section).settings.items():
        head, _, leaf = (s.field or name).partition(".")
        assert (team[head][leaf] if leaf else team[head]) == s.default, name


def test_the_obstacle_instance_has_the_section_settings_and_fitted() -> None:
    instance = sensor_specs("obstacle")
    assert list(instance) == [*FROZEN["obstacle"], "fitted"]
    assert all(instance[k] == FROZEN["obstacle"][k] for k in FROZEN["obstacle"])
    assert sensor_specs("neighbour")["rate"] == FROZEN["neighbour"]["rate"]
