"""The tick state's (scenarios, robots) layout: a stacked group's state is its members' rows,
and each member's view of it holds exactly the state of the same run alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fctl.engine.group import SimulationGroup
from fctl.engine.observers import Frame, Observer
from fctl.engine.simulation import Simulation
from fctl.engine.state import TickState
from fctl.geometry import relative_state
from fctl.schema import TICK_FIELDS

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "missions" / "paper" / "fig5_serial.mission"


def test_grid_and_member_views_follow_the_scenario_major_rows() -> None:
    rng = np.random.default_rng(3)
    poses = rng.normal(size=(6, 3))
    # Two scenarios of three robots in a chain; a group's targets are rows of the whole state.
    local = np.array([-1, 0, 1])
    targets = np.concatenate([local, np.where(local >= 0, local + 3, -1)])
    ranges = rng.random((6, 4))
    state = TickState(0.5, 10, poses, targets, {"d_meas": rng.random(6), "obstacle_ranges": ranges}, scenarios=2)
    assert state.grid("d_meas").shape == (2, 3) and state.grid("obstacle_ranges").shape == (2, 3, 4)
    np.testing.assert_array_equal(state.grid("x")[1], poses[3:, 0])
    state.truth()  # over both scenarios at once
    second = state.member(1, local)
    assert second.scenarios == 1 and second.robots == 3
    np.testing.assert_array_equal(second["obstacle_ranges"], ranges[3:])
    # The member's truth is the group's sliced, and equals its own team's computed alone.
    for got, alone in zip(second.truth(), relative_state(poses[3:], local), strict=True):
        np.testing.assert_array_equal(got, alone)


class _Keep(Observer):
    reads_cast = False

    def __init__(self) -> None:
        self.states: list[TickState] = []

    def tick(self, frame: Frame) -> None:
        self.states.append(frame.state)


def _member(seed: int, keep: _Keep) -> Simulation:
    return Simulation.from_mission(FIG5, {"duration": "3s", "dynamics": "kinematic", "neighbour.noise_d": "0.01"}, seed=seed, observers=[keep])


def test_a_stacked_members_states_are_those_of_the_run_alone() -> None:
    alone = [_Keep(), _Keep()]
    for seed, keep in zip((1, 2), alone, strict=True):
        _member(seed, keep).run()
    stacked = [_Keep(), _Keep()]
    group = SimulationGroup([_member(seed, keep) for seed, keep in zip((1, 2), stacked, strict=True)])
    group.run()
    assert group.tick == "stacked"
    names = [f.name for f in TICK_FIELDS if not f.optional]  # a differential drive has no vy
    for mine, theirs in zip(stacked, alone, strict=True):
        assert len(mine.states) == len(theirs.states) == 61
        for a, b in zip(mine.states, theirs.states, strict=True):
            for name in names:
                np.testing.assert_array_equal(a[name], b[name], err_msg=name)
