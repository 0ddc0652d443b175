"""The engine's plumbing for the formation families: a leaderless team's robot 1 runs its
mode's law instead of the leader's reference, the kernel hands the laws the link table and the
sensor they read, a scenario that cannot feed a link law is refused by field, and the stacked
group steps such runs one by one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from family_support import DT, positions, team

import fctl
from fctl.automaton.model import Mode, Term, single_mode
from fctl.engine.group import SimulationGroup
from fctl.engine.simulation import Simulation
from fctl.errors import ParameterError
from fctl.registry import get_law
from fctl.registry.commands import refusals
from fctl.registry.drives import get_drive
from fctl.registry.sensors import SensorSpec

SHAPE = ((0.0, 0.0), (1.0, 0.0), (0.5, 0.8))
START = ((0.3, -0.2, 0.0), (1.1, 0.3, 1.0), (0.4, 1.2, -2.0))
PAIRS = [(0, 1), (1, 2), (2, 0)]


def _first_step(leaderless: bool) -> np.ndarray:
    return positions(team("consensus", START, PAIRS, SHAPE, k=0.5, duration=0.1, leaderless=leaderless))[1] - np.asarray(START)[:, :2]


def test_a_leaderless_robot_1_moves_under_its_modes_law() -> None:
    p, c = np.asarray(START)[:, :2], np.asarray(SHAPE)
    law = 0.5 * np.array([sum((p[j] - p[i]) - (c[j] - c[i]) for j in range(3) if j != i) for i in range(3)])
    step = _first_step(leaderless=True)
    assert np.abs(step - DT * law).max() < 1e-12
    assert np.linalg.norm(step[0]) > 1e-3
    # With a leader, robot 1 follows its reference (standing still) and the others the law.
    led = _first_step(leaderless=False)
    assert not led[0].any() and np.abs(led[1:] - DT * law[1:]).max() < 1e-12


def test_a_leaderless_team_runs_the_law_on_every_robots_drive() -> None:
    car, omni = get_drive("ackermann"), get_drive("omni")
    law = get_law("consensus")
    assert [r.robots for r in refusals([law], [car, omni, car], False, leaderless=True)] == [(0, 2)]
    assert [r.robots for r in refusals([law], [car, omni, car], False)] == [(2,)]


@pytest.mark.parametrize(
    "change,key",
    [
        (lambda sc: dataclasses.replace(sc, links=None), "links"),
        (lambda sc: dataclasses.replace(sc, sensors=()), "sensors"),
        (lambda sc: dataclasses.replace(sc, sensors=sc.sensors + (dataclasses.replace(sc.sensors[0], name="other"),)), "sensors"),
        (lambda sc: dataclasses.replace(sc, sensors=(SensorSpec("mocap", "relpos", {"frame": "body"}),)), "mocap.frame"),
        (lambda sc: dataclasses.replace(sc, sensors=(SensorSpec("mocap", "relpos", {"frame": "world"}, ({}, {"frame": "body"}, {})),)), "mocap.frame"),
        (lambda sc: dataclasses.replace(sc, links=dataclasses.replace(sc.links, shape=None)), "links[0]"),
    ],
    ids=["no-links", "no-sensor", "two-sensors", "wrong-frame", "one-robot-wrong-frame", "unknown-displacement"],
)  # fmt: skip
def test_a_scenario_that_cannot_feed_its_link_law_is_refused_by_field(change: object, key: str) -> None:
    sc = change(team("consensus", START, PAIRS, SHAPE))  # type: ignore[operator]
    with pytest.raises(ParameterError) as err:
        sc.validate()
    assert err.value.name == key


def test_a_leaderless_team_refuses_a_law_that_tracks_a_target() -> None:
    sc = team("consensus", START, PAIRS, SHAPE)
    tracking = dataclasses.replace(sc, automaton=single_mode(Mode("go", (Term("serial", ()),))))
    with pytest.raises(ParameterError) as err:
        tracking.validate()
    assert err.value.name == "leaderless"
    dataclasses.replace(tracking, leaderless=False).validate()  # with a leader it may track


def test_a_leaderless_run_reports_no_target_events() -> None:
    # Robot i's logged target is robot i - 1 and most are outside the neighbour sensor's view
    # from these starts; no law reads them, so nothing is lost.
    res = fctl.simulate(team("consensus", START, PAIRS, SHAPE, duration=1.0))
    assert not [e for e in res.events if e["kind"] in ("target_lost", "target_found")]


def test_the_kernel_builds_the_link_table_and_the_sensor_kinds_once() -> None:
    sim = Simulation(team("bearing", START, PAIRS, SHAPE, duration=0.1), keep_arrays=False)
    sim.reset()
    kernel = sim._kernel
    table = kernel.link_table
    assert table is not None and table.linked.sum() == 6 and not table.linked.flags.writeable
    assert math.isclose(table.gx[0, 1], 1.0) and math.isclose(table.gx[1, 0], -1.0)
    assert dict(kernel.sensor_kinds) == {"bearing": "cam"}
    sim.close()


def test_a_group_of_link_runs_is_stepped_each() -> None:
    sims = [Simulation(dataclasses.replace(team("consensus", START, PAIRS, SHAPE, duration=0.5), seed=s), keep_arrays=False) for s in (0, 1)]
    group = SimulationGroup(sims)
    group.run()
    assert group.tick == "each (links or a leaderless team)"
