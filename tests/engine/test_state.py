"""The tick state's (scenarios, robots) layout: a stacked group's state is its members' rows,
and each member's view of it holds exactly the state of the same run alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fctl import fast
from fctl.engine import state as state_module
from fctl.engine.group import SimulationGroup
from fctl.engine.observers import Frame, Observer
from fctl.engine.simulation import Simulation
from fctl.engine.state import TickState
from fctl.geometry import relative_state
from fctl.scenario.spec import NeighbourSensor
from fctl.schema import TICK_FIELDS
from fctl.sensing.neighbour import NeighbourSensorModel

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



class _Truths(Observer):
    """Each tick's ground truth as the state holds it, and relative_state of its poses."""

    reads_cast = False

    def __init__(self) -> None:
        self.pairs: list[tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]] = []

    def tick(self, frame: Frame) -> None:
        state = frame.state
        self.pairs.append((state.truth(), relative_state(state.poses, state.targets)))


def test_the_truth_a_sample_computed_is_the_states_own_and_only_for_its_poses(monkeypatch: pytest.MonkeyPatch) -> None:
    # The neighbour sample's relative_state of the tick's poses is the state's ground truth:
    # bit for bit what the state would compute, in every tick the sensor sampled; the state
    # computes it itself only in the others.
    computed = []

    def counted(poses: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, ...]:
        computed.append(1)
        return relative_state(poses, targets)

    monkeypatch.setattr(state_module, "relative_state", counted)
    keep = _Truths()
    overrides = {"duration": "3s", "dynamics": "kinematic", "neighbour.noise_d": "0.01", "neighbour.rate": "10Hz"}
    with fast.using("numpy"):  # the twins' fused sample keeps no truth: the state computes it
        Simulation.from_mission(FIG5, overrides, seed=4, observers=[keep]).run()
    assert len(keep.pairs) == 61
    assert 25 <= len(computed) <= 36  # the ticks the 10 Hz sensor did not sample, of 61 at 20 Hz
    for mine, alone in keep.pairs:
        for a, b in zip(mine, alone, strict=True):
            np.testing.assert_array_equal(a, b)
    # The truth is the sample's only for the same tick and the same poses array.
    model = NeighbourSensorModel(NeighbourSensor(range=3.0, fov=np.pi, line_of_sight=False), np.array([-1, 0, 1]), 0.128, 0.09, np.random.default_rng(1))
    poses = np.array([[0.0, 0.0, 0.1], [-0.8, 0.1, 0.0], [-1.6, -0.1, 0.2]])
    with fast.using("numpy"):
        model.update(0.5, poses, None, np.arange(3))
    truth = model.truth_of(0.5, poses)
    assert truth is not None
    for a, b in zip(truth, relative_state(poses, model.targets), strict=True):
        np.testing.assert_array_equal(a, b)
    assert model.truth_of(0.5, poses.copy()) is None
    assert model.truth_of(0.55, poses) is None
