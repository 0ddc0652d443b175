"""Issue 22, items 8 (first part), 11, 12, 13, 19 (first part) and 21: the step API and the
learning environments. Observations are the caller's own arrays; the envs survive robots leaving
the world; every size a user passes is bounded; seeds follow the command line's rules; bad
commands are fctl's own error; robot ids are 1..N and ``close()`` keeps the final pose."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_support import TINY, Result, cli, write_mission

import fctl
from fctl.engine import Observation, Simulation
from fctl.errors import ParameterError

gymnasium = pytest.importorskip("gymnasium")
pettingzoo = pytest.importorskip("pettingzoo")

import fctl.envs  # noqa: E402
from fctl.envs import EnvConfig, FormationEnv, FormationParallelEnv  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "missions" / "paper" / "fig5_serial.mission"

# Three robots with noisy, slow neighbour sensing (readings are held between samples) and an
# obstacle fan at a wall: every part of an observation carries values the run goes on using.
HELD = """\
mission held
world wall
robot diffdrive
team at (3, -1.5, -60deg), (2.2, -1.2, -40deg), (1.4, -1.0, -30deg)
leader v=0.2 omega=0.1
duration 3s
seed 4
dynamics kinematic
neighbour range=3 fov=240deg noise_d=0.02 noise_beta=2deg rate=5Hz
obstacle rays=8 range=1.5 noise=0.01
serial d0=0.8 beta0=0deg k=0.5
"""

# Followers of a slow leader near the world's -x edge, in a world of their own (x from -2).
FIELD = """\
name: backing_field
ground: true
bounds: {xmin: -2, xmax: 10, ymin: -3, ymax: 3}
"""
BACKING = """\
mission backing
world "field.yaml"
robot diffdrive
team at (0, 0, 0deg), (-0.8, 0.3, 0deg), (-1.5, -0.3, 0deg)
leader v=0.05 omega=0
duration 6s
dynamics kinematic
neighbour range=3 fov=240deg
obstacle rays=4 range=1.0
serial d0=0.8 beta0=0deg k=0.5
"""


# -- item 8: observations do not alias the engine's state -----------------------------------
def _arrays(obs: Observation) -> list[np.ndarray]:
    parts = [obs.target, obs.obstacle, obs.truth] + ([obs.neighbours] if obs.neighbours is not None else [])
    found = [getattr(p, f.name) for p in parts for f in dataclasses.fields(p)]
    return [a for a in [*found, obs.mode, obs.proposed, obs.setpoint] if isinstance(a, np.ndarray)]


def _vandalise(obs: Observation) -> None:
    for a in _arrays(obs):
        if a.dtype == bool:
            a[...] = ~a
        elif a.dtype.kind == "i":
            a[...] = 0  # mode indices, neighbour ids
        else:
            a *= 0.5


def _stepped(path: Path, vandal: bool) -> tuple[np.ndarray, list[Observation]]:
    sim = Simulation.from_mission(path, observe_neighbours=True)
    obs = sim.reset()
    seen = [obs]
    while not sim.done:
        if vandal:
            _vandalise(obs)
        obs = sim.step()
        seen.append(obs)
    return sim.close().poses, seen


def test_writing_into_observations_changes_neither_the_run_nor_other_observations(tmp_path: Path) -> None:
    path = write_mission(tmp_path, "held.mission", HELD)
    clean, clean_obs = _stepped(path, vandal=False)
    poses, _ = _stepped(path, vandal=True)
    assert np.array_equal(poses, clean)
    # An observation kept from an earlier tick still holds that tick's values.
    kept = clean_obs[3]
    again = _stepped(path, vandal=False)[1][3]
    for a, b in zip(_arrays(kept), _arrays(again), strict=True):
        assert np.array_equal(a, b)


def test_writing_into_an_envs_observations_changes_nothing(tmp_path: Path) -> None:
    path = write_mission(tmp_path, "held.mission", HELD)

    def episode(vandal: bool) -> np.ndarray:
        env = FormationEnv(path, robot=2, config=EnvConfig(neighbours=2))
        obs, info = env.reset(seed=1)
        done = False
        while not done:
            action = np.array([0.1, 0.2])
            if vandal:
                obs *= 0.5
                info["proposed"] *= 0.5
                assert env.observation is not None
                _vandalise(env.observation)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        assert env.results is not None
        return env.results.poses

    assert np.array_equal(episode(True), episode(False))


# -- item 11: every env survives robots leaving the world -----------------------------------
EnvFactory = Callable[[Path, EnvConfig | None, int], Any]


def _single(path: Path, config: EnvConfig | None, robot: int) -> Any:
    return FormationEnv(path, robot=robot, config=config)


def _parallel(path: Path, config: EnvConfig | None, robot: int) -> Any:
    return FormationParallelEnv(path, config=config)


ENVS: dict[type, EnvFactory] = {FormationEnv: _single, FormationParallelEnv: _parallel}


def _env_classes() -> set[type]:
    return {
        obj
        for name in fctl.envs.__all__
        if inspect.isclass(obj := getattr(fctl.envs, name))
        and issubclass(obj, (gymnasium.Env, pettingzoo.ParallelEnv))
    }


def _play(env: Any, policy: Callable[[Any, str | None], Any], seed: int) -> tuple[int, list[float]]:
    """Run one episode to its end; the number of steps and every reward."""
    rewards: list[float] = []
    if isinstance(env, pettingzoo.ParallelEnv):
        observations, _ = env.reset(seed=seed)
        steps = 0
        while env.agents:
            observations, r, terminations, truncations, _ = env.step({a: policy(env, a) for a in env.agents})
            rewards += r.values()
            steps += 1
            for a, obs in observations.items():
                assert env.observation_space(a).contains(obs), a
        assert all(truncations.values()) and not any(terminations.values())
        return steps, rewards
    env.reset(seed=seed)
    steps, truncated = 0, False
    while not truncated:
        obs, r, terminated, truncated, _ = env.step(policy(env, None))
        assert not terminated and env.observation_space.contains(obs)
        rewards.append(float(r))
        steps += 1
    return steps, rewards


@pytest.mark.parametrize("cls", list(ENVS), ids=lambda c: c.__name__)
def test_random_play_on_fig5_runs_to_truncation(cls: type) -> None:
    # Fig. 5's leader circles out of the world's bounds at t = 69.8 s; random followers leave
    # them much earlier. Neither is a collision, and neither ends the episode.
    assert _env_classes() == set(ENVS)  # every env class of fctl.envs is tested here
    env = ENVS[cls](FIG5, None, 2)
    spaces: dict[str | None, Any] = {}

    def random_action(env: Any, agent: str | None) -> Any:
        if agent not in spaces:
            spaces[agent] = env.action_space(agent) if agent is not None else env.action_space
            spaces[agent].seed(7)
        return spaces[agent].sample()

    steps, rewards = _play(env, random_action, seed=3)
    assert steps == 2400 and env.results.t[-1] == pytest.approx(120.0)
    assert np.isfinite(rewards).all()
    summary = env.results.summary
    assert summary["complete"] is True and summary["out_of_bounds"] >= 1
    env.close()


# The single-robot env learns one follower at a time; the parallel env drives both at once.
BACKERS = [(FormationEnv, 2), (FormationEnv, 3), (FormationParallelEnv, 0)]


@pytest.mark.parametrize(("cls", "robot"), BACKERS, ids=["FormationEnv-2", "FormationEnv-3", "FormationParallelEnv"])
def test_followers_backing_out_of_the_world_at_full_speed(tmp_path: Path, cls: type, robot: int) -> None:
    write_mission(tmp_path, "field.yaml", FIELD)
    path = write_mission(tmp_path, "backing.mission", BACKING)
    env = ENVS[cls](path, EnvConfig(terminate_on_collision=True), robot)

    def backwards(env: Any, agent: str | None) -> Any:
        space = env.action_space(agent) if agent is not None else env.action_space
        return np.array([space.low[0], 0.0])

    steps, rewards = _play(env, backwards, seed=0)
    assert steps == 120
    events = env.results.events
    gone = {e["robot"] for e in events if e["kind"] == "out_of_bounds"}
    backed = {2, 3} if cls is FormationParallelEnv else {robot}
    assert backed <= gone
    # Leaving the world is not a collision: no penalty, nothing terminated the episode.
    assert not [e for e in events if e["kind"] == "collision"]
    assert max(rewards) <= 0.0 and min(rewards) > -10.0
    env.close()


# -- item 12: sizes a user passes are bounded ----------------------------------------------
def test_env_config_sizes_are_bounded_before_anything_is_built(tmp_path: Path, make_scenario) -> None:
    with pytest.raises(ParameterError, match="neighbours") as err:
        EnvConfig(neighbours=10**9)
    assert "N - 1" in str(err.value)
    path = write_mission(tmp_path, "held.mission", HELD)  # three robots: two others to see
    for cls in ENVS:
        with pytest.raises(ParameterError, match=r"neighbours: 3 slots for a team of 3"):
            ENVS[cls](path, EnvConfig(neighbours=3), 2)
        ENVS[cls](path, EnvConfig(neighbours=2), 2).close()
    with pytest.raises(ParameterError, match="proposed"):
        EnvConfig(proposed="yes")  # type: ignore[arg-type]
    sc = make_scenario([(0.0, 0.0, 0.0), (-0.8, 0.0, 0.0)], {"serial": {}}, obstacle={"rays": 10**9})
    with pytest.raises(ParameterError, match="obstacle.rays.*1024"):
        sc.validate()


# -- item 13: the command line's seed rules -------------------------------------------------
# (command-line text, the same value through the API, accepted)
SEEDS = [
    ("0", 0, True),
    ("7", np.int64(7), True),
    ("4294967295", 2**32 - 1, True),
    ("-1", -1, False),
    ("1.5", 1.5, False),
    ("4294967296", 2**32, False),
    ("1099511627776", 2**40, False),
    ("True", True, False),
]


def test_reset_takes_exactly_the_seeds_fctl_run_takes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = write_mission(tmp_path, text=TINY)
    for text, value, accepted in SEEDS:
        try:
            r = cli(capsys, "run", mission, "--seed", text, "--no-plots", "--quiet", "--out", tmp_path / "run")
        except SystemExit as stop:  # argparse refuses the option itself
            r = Result(int(stop.code or 0), *capsys.readouterr())
        assert r.code == (0 if accepted else 2), (text, r.err)
        sim = Simulation.from_mission(mission)
        if accepted:
            sim.reset(seed=value)
            assert sim.scenario.seed == int(value)
            sim.close()
            continue
        assert "Traceback" not in r.err and "--seed" in r.err and "2^32 - 1" in r.err, text
        with pytest.raises(ParameterError, match=r"seed: must be a whole number from 0 to 2\^32 - 1"):
            sim.reset(seed=value)
        for cls in ENVS:
            with pytest.raises(ParameterError, match="seed"):
                ENVS[cls](mission, None, 2).reset(seed=value)


def test_a_seed_given_as_text_is_refused_through_the_api(tmp_path: Path) -> None:
    sim = Simulation.from_mission(write_mission(tmp_path))
    with pytest.raises(ParameterError, match="seed.*'7'"):
        sim.reset(seed="7")  # type: ignore[arg-type]


# -- item 19: bad commands are fctl's own error ---------------------------------------------
BAD_COMMANDS = {
    "text pair": {2: "ab"},
    "complex": {2: 1 + 2j},
    "complex pair": {2: (1 + 2j, 0.0)},
    "text in pair": {2: ("0.1", 0.0)},
    "bool pair": {2: (True, False)},
    "None in pair": {2: (None, 0.0)},
    "ragged array": [[0.1, 0.0], [0.1]],
    "text array": [["a", "b"], ["c", "d"]],
    "a string": "ab",
}


@pytest.mark.parametrize("commands", BAD_COMMANDS.values(), ids=BAD_COMMANDS.keys())
def test_bad_commands_are_a_parameter_error(tmp_path: Path, commands: Any) -> None:
    sim = Simulation.from_mission(write_mission(tmp_path))
    sim.reset()
    with pytest.raises(ParameterError, match="commands"):
        sim.step(commands)
    sim.step({2: (np.float32(0.1), np.int64(0))})  # numpy scalars are real numbers
    sim.close()


@pytest.mark.parametrize("action", [["a", "b"], "ab", [1 + 2j, 0], [True, False]])
def test_bad_env_actions_are_a_parameter_error(tmp_path: Path, action: Any) -> None:
    mission = write_mission(tmp_path)
    single = FormationEnv(mission, robot=2)
    single.reset(seed=0)
    with pytest.raises(ParameterError, match="action"):
        single.step(action)
    parallel = FormationParallelEnv(mission)
    parallel.reset(seed=0)
    with pytest.raises(ParameterError, match="action"):
        parallel.step({"robot_2": action})


# -- item 21: robot ids, the observation property, close() -----------------------------------
def test_robot_ids_are_the_ids_step_takes(tmp_path: Path) -> None:
    sim = Simulation.from_mission(write_mission(tmp_path))
    sim.reset()
    assert sim.robot_ids == [1, 2]
    assert len(sim.body_ids) == 2  # PyBullet's, under their own name
    for rid in sim.robot_ids:
        sim.step({rid: (0.0, 0.0)})
    sim.close()


def test_observation_is_a_property_like_t_tick_and_done(tmp_path: Path) -> None:
    sim = Simulation.from_mission(write_mission(tmp_path))
    first = sim.reset()
    assert isinstance(sim.observation, Observation)
    assert sim.observation.tick == sim.tick == 0 and sim.observation.t == sim.t
    after = sim.step()
    assert sim.observation.tick == sim.tick == after.tick == 1
    assert np.array_equal(sim.observation.truth.poses, after.truth.poses)
    assert first.tick == 0
    sim.close()


def test_close_after_steps_ends_at_the_current_pose(tmp_path: Path) -> None:
    mission = write_mission(tmp_path, text=TINY.replace("duration 1s", "duration 10s"))
    sim = Simulation.from_mission(mission, out_dir=tmp_path / "run")
    sim.reset()
    for _ in range(100):
        obs = sim.step()
    results = sim.close()
    assert results.t[-1] == pytest.approx(5.0) and len(results.t) == 101
    assert np.array_equal(results.poses[-1], obs.truth.poses)
    rows = [line.split(",") for line in (tmp_path / "run" / "trajectory.csv").read_text().splitlines()[-2:]]
    assert [(float(r[0]), float(r[3])) for r in rows] == [(5.0, x) for x in obs.truth.poses[:, 0]]
    assert results.summary["complete"] is False


def test_close_right_after_reset_returns_the_start(tmp_path: Path) -> None:
    sim = Simulation.from_mission(write_mission(tmp_path))
    obs = sim.reset()
    results = sim.close()
    assert results.t.tolist() == [0.0]
    assert np.array_equal(results.poses[0], obs.truth.poses)
