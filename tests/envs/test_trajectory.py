"""An agent whose action is the automaton's own proposal flies the mission's run exactly: actions
go through the same saturation as the automaton's commands, nothing is rounded on the way."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import fctl  # noqa: E402
from fctl.engine import Results  # noqa: E402
from fctl.envs import FormationEnv, FormationParallelEnv  # noqa: E402

ARRAYS = ("poses", "v", "omega", "d", "beta", "gamma", "d_meas", "beta_meas", "lost", "mode", "d0", "beta0")


def _plain_run(path: Path, seed: int) -> Results:
    return fctl.simulate(fctl.compile(path, {"seed": str(seed)}).scenario)


def _assert_byte_identical(got: Results, want: Results) -> None:
    for name in ARRAYS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
    assert got.events == want.events


def test_parallel_agents_on_the_automatons_proposal_reproduce_the_run(serial_mission: Path) -> None:
    env = FormationParallelEnv(serial_mission)
    _, infos = env.reset(seed=9)
    saturated = 0
    while env.agents:
        actions = {a: infos[a]["proposed"] for a in env.agents}
        saturated += sum(not env.action_space(a).contains(act) for a, act in actions.items())
        _, _, _, _, infos = env.step(actions)
    assert env.results is not None
    _assert_byte_identical(env.results, _plain_run(serial_mission, 9))
    # The start is off the formation: some proposals are beyond the robot's limits, so this run
    # did go through saturation (and the acceleration bound), not around it.
    assert saturated > 0


def test_single_robot_on_the_automatons_proposal_reproduces_the_run(serial_mission: Path) -> None:
    env = FormationEnv(serial_mission, robot=3)
    _, info = env.reset()  # unseeded: the mission's own seed
    done = False
    while not done:
        _, _, term, trunc, info = env.step(info["proposed"])
        done = term or trunc
    assert env.results is not None
    _assert_byte_identical(env.results, _plain_run(serial_mission, 5))


def test_another_command_changes_the_run(serial_mission: Path) -> None:
    # The comparison above can fail: one tick of a different command moves the trajectory.
    env = FormationEnv(serial_mission, robot=3)
    _, info = env.reset(seed=9)
    first = True
    done = False
    while not done:
        action = info["proposed"] + (np.array([0.01, 0.0]) if first else 0.0)
        first = False
        _, _, term, trunc, info = env.step(action)
        done = term or trunc
    assert env.results is not None
    plain = _plain_run(serial_mission, 9)
    assert not np.array_equal(env.results.poses, plain.poses)
    assert np.array_equal(env.results.poses[:, :2], plain.poses[:, :2])  # robots 1, 2 unaffected
