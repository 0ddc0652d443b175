"""A holonomic drive's lateral speed vy through the engine: ``Simulation.step`` takes it, the
observation proposes it, ``Results``, ``trajectory.csv`` and ``RunData`` hold it; a team
without a holonomic drive keeps its two-number commands and its columns."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.engine import Simulation
from fctl.errors import ParameterError
from fctl.results import load_run
from fctl.results.record import TRAJECTORY_COLUMNS, trajectory_columns

MISSION = "{team}team 3 column spacing=1\nleader v=0.1 omega=0\nobstacle enabled=off\ndynamics kinematic\nduration 2s\n\nserial d0=1 k=0.8\n"
OMNI, MIXED, DIFF = "robot omni\n", "robot diffdrive\nrobots 3: profile omni\n", "robot diffdrive\n"


def _mission(folder: Path, team: str) -> Path:
    path = folder / "m.mission"
    path.write_text(MISSION.format(team=team))
    return path


def test_a_step_command_moves_an_omni_robot_sideways(tmp_path: Path) -> None:
    sim = Simulation.from_mission(_mission(tmp_path, OMNI))
    obs = sim.reset()
    assert obs.proposed.shape == (3, 3)  # (v, omega, vy) per robot
    start = obs.truth.poses[2].copy()
    for _ in range(20):
        obs = sim.step({3: (0.0, 0.0, 0.2)})
    results = sim.close()
    moved = obs.truth.poses[2] - start
    # 20 ticks at 20 Hz, the lateral speed ramping up at accel_max (1 m/s^2, 0.05 m/s a tick)
    # from rest to 0.2 m/s and then held: 0.05 s * (0.05 + 0.1 + 0.15 + 0.2 * 17) m/s.
    assert moved[0] == pytest.approx(0.0, abs=1e-12) and moved[2] == 0.0
    assert moved[1] == pytest.approx(0.05 * (0.05 + 0.1 + 0.15 + 0.2 * 17), rel=1e-12)
    assert results.vy is not None and results.vy.shape == results.v.shape
    assert results.vy[1:21, 2].max() == pytest.approx(0.2)


GLIDE = """\
from fctl.registry.laws import Param, register_law


@register_law("glide", params={"vx": Param(0.0, "speed"), "vy": Param(0.0, "speed")}, needs=(), command="velocity", frame="world")
def glide(x, p):
    return p["vx"], p["vy"]
"""


@pytest.mark.usefixtures("forget_user_code")
def test_nan_lets_the_automaton_decide_each_of_the_three_numbers(tmp_path: Path) -> None:
    (tmp_path / "glide.py").write_text(GLIDE)
    mission = _mission(tmp_path, OMNI)
    mission.write_text('use "glide.py"\n' + mission.read_text().replace("serial d0=1 k=0.8", "glide vx=0.05 vy=0.1"))
    free = Simulation.from_mission(mission).run()
    sim = Simulation.from_mission(mission)
    obs = sim.reset()
    nan = np.full((3, 3), np.nan)
    while not sim.done:
        # every other tick robot 2 is given the proposal's (v, omega) as two numbers
        obs = sim.step(nan if obs.tick % 2 else {2: tuple(obs.proposed[1, :2])})
    stepped = sim.close()
    np.testing.assert_array_equal(stepped.poses, free.poses)
    assert free.vy is not None and free.vy[-1, 1:] == pytest.approx(0.1)  # the velocity law's, sideways


@pytest.mark.parametrize(
    "team, commands, message",
    [
        (MIXED, {2: (0.1, 0.0, 0.2)}, "robot 2: its drive 'diffdrive' cannot move sideways"),
        (DIFF, {2: (0.1, 0.0, 0.2)}, "give \\(v, omega\\), two numbers"),
        (DIFF, np.zeros((3, 3)), "must have shape \\(3, 2\\), got \\(3, 3\\)"),
        (OMNI, {2: (0.1, 0.0, 0.2, 0.0)}, "give \\(v, omega\\) or \\(v, omega, vy\\)"),
    ],
    ids=["vy-to-a-diffdrive-of-a-mixed-team", "vy-to-a-diffdrive-team", "array-of-three", "four-numbers"],
)
def test_a_lateral_speed_where_no_drive_takes_it_is_refused(tmp_path: Path, team: str, commands: object, message: str) -> None:
    sim = Simulation.from_mission(_mission(tmp_path, team))
    sim.reset()
    with pytest.raises(ParameterError, match=message):
        sim.step(commands)  # type: ignore[arg-type]
    sim.close()


def test_a_diffdrive_team_proposes_two_numbers_and_its_results_have_zero_vy(tmp_path: Path) -> None:
    sim = Simulation.from_mission(_mission(tmp_path, DIFF))
    assert sim.reset().proposed.shape == (3, 2)
    results = sim.run()
    assert results.vy is not None and results.vy.shape == results.v.shape and not results.vy.any()


@pytest.mark.parametrize("team, lateral", [(OMNI, True), (MIXED, True), (DIFF, False)], ids=["omni", "mixed", "diffdrive"])
def test_trajectory_csv_has_a_vy_column_only_for_a_team_with_a_holonomic_drive(tmp_path: Path, team: str, lateral: bool) -> None:
    out = tmp_path / "run"
    assert main(["run", str(_mission(tmp_path, team)), "--no-plots", "--quiet", "--out", str(out)]) == 0
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == (trajectory_columns(True) if lateral else TRAJECTORY_COLUMNS)
    assert header[header.index("omega") + 1 : header.index("omega") + 2] == (["vy"] if lateral else ["mode"])
    run = load_run(out)
    assert run.lateral is lateral and run.vy.shape == run.v.shape
    if not lateral:
        assert not run.vy.any()
        return
    # The same run in memory: the file's vy is the applied one, bit for bit.
    results = Simulation.from_mission(_mission(tmp_path, team)).run()
    assert results.vy is not None
    np.testing.assert_array_equal(run.vy, results.vy)
    np.testing.assert_array_equal(run.v, results.v)
