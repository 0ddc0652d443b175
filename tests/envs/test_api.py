"""The environments pass PettingZoo's and Gymnasium's own API checkers; spaces, layout, errors."""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402

from fctl.envs import EnvConfig, FormationEnv, FormationParallelEnv  # noqa: E402
from fctl.errors import FctlError, ParameterError  # noqa: E402

CONFIGS = {
    "default": EnvConfig(),
    "everything": EnvConfig(neighbours=2, own_motion=True, proposed=True, effort_weight=0.1, error_source="measured"),
    "target-only": EnvConfig(lost=False, target_motion=False, obstacle_ranges=False, setpoint=False),
}

# What check_env may say about these envs, and why that is intended: actions are in the robot's
# own units and limits (not [-1, 1]); set-points and distances have no guaranteed bound; the env
# is not registered with gymnasium.make, so it has no spec.
EXPECTED_WARNINGS = ("normalized space", "minimum value is -infinity", "maximum value is infinity", "not having a spec")


@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_parallel_api_test_passes(serial_mission: Path, config: EnvConfig) -> None:
    env = FormationParallelEnv(serial_mission, config=config)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the API test reports soft failures as warnings
        parallel_api_test(env, num_cycles=1000)
    env.close()


@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_gymnasium_check_env_passes(serial_mission: Path, config: EnvConfig) -> None:
    env = FormationEnv(serial_mission, robot=3, config=config)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    unexpected = [str(w.message) for w in caught if not any(e in str(w.message) for e in EXPECTED_WARNINGS)]
    assert unexpected == []
    env.close()


def test_crash_mission_passes_both_checkers(crash_mission: Path) -> None:
    # Collisions and a wall in the scene; terminating on collision ends episodes early.
    config = EnvConfig(terminate_on_collision=True)
    parallel_api_test(FormationParallelEnv(crash_mission, config=config), num_cycles=1000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(FormationEnv(crash_mission, robot=4, config=config))


def test_agents_spaces_and_columns(serial_mission: Path) -> None:
    env = FormationParallelEnv(serial_mission, config=EnvConfig(neighbours=2, own_motion=True))
    assert env.possible_agents == ["robot_2", "robot_3"] and env.agents == []
    obs, infos = env.reset(seed=0)
    assert env.agents == ["robot_2", "robot_3"] and set(obs) == set(infos) == set(env.agents)
    act = env.action_space("robot_2")
    # The diffdrive profile's limits (robots/diffdrive.yaml).
    assert act.low.tolist() == [-0.5, -4.0] and act.high.tolist() == [0.5, 4.0]
    space = env.observation_space("robot_3")
    assert space.dtype == np.float32 and space.shape == (len(env.columns),)
    assert env.columns[:6] == ["target.d", "target.beta", "target.gamma", "target.lost", "target.v", "target.omega"]
    assert env.columns[6:14] == [f"obstacle.range[{r}]" for r in range(8)]
    assert env.columns[14:18] == ["setpoint.d0", "setpoint.beta0", "own.v", "own.omega"]
    assert len(env.columns) == 18 + 2 * 4
    ranges = slice(6, 14)
    assert np.all(space.low[ranges] == 0.0) and np.all(space.high[ranges] == np.float32(1.5))
    assert space.low[0] == 0.0 and space.high[0] == np.inf
    env.close()


def _expected_row(full, i: int, own: tuple[float, float], slots: int) -> list[float]:
    """Robot i's row written out by hand from the engine's observation."""
    tm, nb = full.target, full.neighbours
    row = [tm.d[i], tm.beta[i], tm.gamma[i], float(tm.lost[i]), tm.v[i], tm.omega[i]]
    row += list(full.obstacle.ranges[i])
    row += [full.setpoint[i, 0], full.setpoint[i, 1], own[0], own[1], full.proposed[i, 0], full.proposed[i, 1]]
    seen = np.flatnonzero(nb.mask[i])
    nearest = seen[np.argsort(nb.d[i, seen], kind="stable")]
    for s in range(slots):
        if s < len(nearest):
            c = nearest[s]
            row += [nb.d[i, c], nb.beta[i, c], nb.gamma[i, c], 1.0]
        else:
            row += [0.0, 0.0, 0.0, 0.0]
    return row


def test_observation_rows_are_each_robots_own_readings(serial_mission: Path) -> None:
    # Two slots, one per other robot (at most N - 1): a robot out of sight leaves a padding slot.
    slots = 2
    env = FormationParallelEnv(serial_mission, config=EnvConfig(neighbours=slots, own_motion=True, proposed=True))
    obs, _ = env.reset(seed=2)
    for a in env.possible_agents:
        env.action_space(a).seed(7)
    steps = [(obs, env.observation)]
    while env.agents:
        obs, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
        steps.append((obs, env.observation))
    res = env.results
    assert res is not None
    for k, (rows, full) in enumerate(steps):
        for agent, i in (("robot_2", 1), ("robot_3", 2)):
            # own.v/omega: the command applied during the step that led here (zero at the start).
            own = (0.0, 0.0) if k == 0 else (res.v[k - 1, i], res.omega[k - 1, i])
            expect = np.array(_expected_row(full, i, own, slots), dtype=np.float32)
            assert rows[agent].tolist() == expect.tolist(), (k, agent)
        assert full.neighbours.mask[1:].sum(axis=1).max() <= 2
    env.close()


def test_import_without_the_extra_names_it(monkeypatch) -> None:
    for name in [m for m in sys.modules if m == "fctl.envs" or m.startswith("fctl.envs.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pettingzoo", None)  # what an uninstalled package looks like
    with pytest.raises(ImportError, match=r"fctl.envs needs the 'rl' extra.*pettingzoo.*pip install 'fctl\[rl\]'"):
        importlib.import_module("fctl.envs")


def test_bad_arguments_are_refused_with_the_field_named(serial_mission: Path, make_scenario) -> None:
    path = serial_mission
    with pytest.raises(ParameterError, match="robot 1 is not a follower"):
        FormationEnv(path, robot=1)
    with pytest.raises(ParameterError, match="render_mode"):
        FormationParallelEnv(path, render_mode="human")
    with pytest.raises(ParameterError, match="overrides"):
        FormationEnv(make_scenario([(0, 0, 0), (-1, 0, 0)], {"serial": {}}), overrides={"seed": "1"})
    with pytest.raises(ParameterError, match="max_ticks"):
        EnvConfig(max_ticks=0)
    with pytest.raises(ParameterError, match="collision_penalty"):
        EnvConfig(collision_penalty=float("nan"))
    env = FormationEnv(path, robot=2, config=EnvConfig(max_ticks=3))
    env.reset()
    with pytest.raises(ParameterError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ParameterError, match="action"):
        env.step(np.zeros(3))
    for _ in range(3):
        *_, truncated, _ = env.step(np.zeros(2))
    assert truncated
    with pytest.raises(FctlError, match="reset"):
        env.step(np.zeros(2))
    par = FormationParallelEnv(path)
    par.reset()
    with pytest.raises(ParameterError, match="robot_9"):
        par.step({"robot_9": np.zeros(2)})
    par.close()


def test_a_scenario_built_in_code_is_accepted(make_scenario) -> None:
    sc = make_scenario([(0, 0, 0), (-1, 0.2, 0)], {"serial": {"k": 1.0}}, duration=1.0)
    env = FormationEnv(sc, robot=2)
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and info["tick"] == 0 and info["mode"] == "test"
    env.close()


def test_a_mixed_team_gives_each_agent_its_own_action_limits(tmp_path: Path, serial_mission: Path) -> None:
    # Robots 2 and 3 of the serial column are small robots (robots/small.yaml), robot 3 slower.
    mixed = tmp_path / "mixed.mission"
    mixed.write_text(serial_mission.read_text() + "robots 2, 3: profile small\nrobot 3: limits v_max=0.3\n")
    env = FormationParallelEnv(mixed)
    highs = {a: env.action_space(a).high.tolist() for a in env.possible_agents}
    assert highs == {"robot_2": [0.4, 5.0], "robot_3": [0.3, 5.0]}
    first, _ = env.reset(seed=1)
    assert env.observation_space("robot_2").contains(first["robot_2"])
    env.close()
    single = FormationEnv(mixed, robot=3)
    assert single.action_space.high.tolist() == [0.3, 5.0]
    single.close()


# ---- a team with a holonomic drive: actions and observations carry vy --------------------------

EVERYTHING = EnvConfig(own_motion=True, proposed=True, effort_weight=0.1)


def test_an_omni_robot_s_action_is_v_omega_vy_and_a_diffdrive_s_stays_two(mixed_omni_mission: Path) -> None:
    env = FormationParallelEnv(mixed_omni_mission, config=EVERYTHING)
    assert env.action_space("robot_2").shape == (2,) and env.action_space("robot_3").shape == (3,)
    assert env.action_space("robot_3").high[2] == env.action_space("robot_3").high[0]  # vy within v_max
    columns = env.columns
    assert columns[columns.index("own.omega") + 1] == "own.vy"
    assert columns[columns.index("proposed.omega") + 1] == "proposed.vy"
    observations, _ = env.reset()
    start = env.observation.truth.poses[2].copy()
    for _ in range(10):
        observations, rewards, *_ = env.step({"robot_3": np.array([0.0, 0.0, 0.2])})
    moved = env.observation.truth.poses[2] - start
    heading = start[2]  # sideways: to the robot's left, at its heading
    assert moved[:2] @ np.array([np.cos(heading), np.sin(heading)]) == pytest.approx(0.0, abs=1e-12)
    assert moved[:2] @ np.array([-np.sin(heading), np.cos(heading)]) > 0.05
    assert observations["robot_3"][columns.index("own.vy")] == pytest.approx(0.2)
    with pytest.raises(ParameterError, match="give a finite \\(v, omega, vy\\)"):
        env.step({"robot_3": np.array([0.0, 0.0])})
    env.close()


def test_a_single_omni_robot_env_passes_gymnasium_s_checker(omni_mission: Path) -> None:
    env = FormationEnv(omni_mission, robot=2, config=EVERYTHING)
    assert env.action_space.shape == (3,)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(" + "|".join(EXPECTED_WARNINGS) + ")")
        check_env(env, skip_render_check=True)
    env.close()
