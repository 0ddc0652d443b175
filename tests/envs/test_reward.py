"""The reward is what docs/envs.md says: minus the true formation error, minus the collision
penalty when a contact starts (or while it lasts), minus the effort term; each recomputed here
from the run's own arrays and events, not from the environment's code."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from fctl.envs import EnvConfig, FormationEnv, FormationParallelEnv  # noqa: E402

PENALTY = 5.0
AHEAD = np.array([0.5, 0.0])  # full speed straight ahead (diffdrive v_max)
STAY = np.array([0.0, 0.0])


def _error(d: float, beta: float, d0: float, beta0: float) -> float:
    """Distance between where the target is and where it should be, in the follower's frame."""
    return math.hypot(d * math.cos(beta) - d0 * math.cos(beta0), d * math.sin(beta) - d0 * math.sin(beta0))


def test_reward_is_minus_the_true_formation_error(serial_mission: Path) -> None:
    env = FormationParallelEnv(serial_mission)
    env.reset(seed=0)
    for a in env.possible_agents:
        env.action_space(a).seed(1)
    rewards = []
    poses = []
    while env.agents:
        _, rew, *_ = env.step({a: env.action_space(a).sample() * 0.2 for a in env.agents})
        rewards.append(rew)
        full = env.observation
        assert full is not None
        poses.append((full.truth.poses.copy(), full.setpoint.copy()))
    res = env.results
    assert res is not None and len(rewards) == len(res.t) - 1
    for k, rew in enumerate(rewards):
        (p, sp) = poses[k]
        for agent, i in (("robot_2", 1), ("robot_3", 2)):
            # From the ground-truth poses: robot i follows robot i - 1 (a chain).
            dx, dy = p[i - 1, 0] - p[i, 0], p[i - 1, 1] - p[i, 1]
            beta = math.atan2(dy, dx) - p[i, 2]
            from_poses = _error(math.hypot(dx, dy), beta, sp[i, 0], sp[i, 1])
            # From the recorded run: tick k + 1 is where step k arrived.
            from_results = _error(res.d[k + 1, i], res.beta[k + 1, i], res.d0[k + 1, i], res.beta0[k + 1, i])
            assert rew[agent] == pytest.approx(-from_poses, rel=1e-12, abs=1e-15)
            assert rew[agent] == pytest.approx(-from_results, rel=1e-12, abs=1e-15)
    assert min(min(r.values()) for r in rewards) < -0.1  # the formation was far from perfect


def _crash_episode(path: Path, config: EnvConfig):
    """Robots 1 and 2 stay, robot 3 drives into robot 2 (and on, into robot 1), robot 4 into the wall."""
    env = FormationParallelEnv(path, config=config)
    env.reset(seed=0)
    steps = []
    while env.agents:
        out = env.step({"robot_2": STAY, "robot_3": AHEAD, "robot_4": AHEAD})
        steps.append(out)
    assert env.results is not None
    return env, steps, env.results


def test_a_collision_costs_the_penalty_once_when_it_starts(crash_mission: Path) -> None:
    env, steps, res = _crash_episode(crash_mission, EnvConfig(error_weight=0.0, collision_penalty=PENALTY))
    dt = 1.0 / 20.0
    expected = {a: np.zeros(len(steps)) for a in env.possible_agents}
    collisions = [e for e in res.events if e["kind"] == "collision"]
    for e in collisions:
        k = int(round(e["t"] / dt)) - 1  # the engine checks tick k + 1 when it commands it
        for robot in (e["robot"], e["with"]):
            if robot != "obstacle" and robot != 1:
                expected[f"robot_{robot}"][k] -= PENALTY
    got = {a: np.array([rew[a] for _, rew, *_ in steps]) for a in env.possible_agents}
    for a in env.possible_agents:
        assert got[a].tolist() == expected[a].tolist(), a
    # What happened: robot 3 hit robot 2 (both pay, at the same step), robot 4 the wall.
    pairs = {(e["robot"], e["with"]) for e in collisions}
    assert (2, 3) in pairs and (4, "obstacle") in pairs
    assert (got["robot_2"] == -PENALTY).sum() == 1 and (got["robot_4"] == -PENALTY).sum() == 1
    assert np.flatnonzero(got["robot_2"]).tolist() == np.flatnonzero(got["robot_3"])[:1].tolist()
    # Collisions do not end the episode unless configured: it ran to the mission's end.
    assert len(steps) == 80 and all(not any(term.values()) for _, _, term, _, _ in steps)
    assert steps[-1][3] == dict.fromkeys(env.possible_agents, True)


def test_penalise_contact_charges_every_tick_in_contact(crash_mission: Path) -> None:
    env, steps, res = _crash_episode(
        crash_mission, EnvConfig(error_weight=0.0, collision_penalty=PENALTY, penalise_contact=True)
    )
    sc = env.scenario
    radius = sc.robot.radius
    p = res.poses[1:]  # the ticks the steps arrived at
    gap = lambda i, j: np.hypot(*(p[:, i, :2] - p[:, j, :2]).T)  # noqa: E731
    wall = sc.world.signed_distance(p[:, 3, :2]) - radius
    touching = {
        "robot_2": (gap(1, 2) < 2 * radius).astype(int),
        "robot_3": (gap(2, 1) < 2 * radius).astype(int) + (gap(2, 0) < 2 * radius),
        "robot_4": (wall < 0).astype(int),
    }
    for a, contacts in touching.items():
        assert contacts.sum() >= 2, a  # the contacts last several ticks
        assert [rew[a] for _, rew, *_ in steps] == (-PENALTY * contacts).tolist(), a


def test_terminate_on_collision_ends_the_episode_for_everyone(crash_mission: Path) -> None:
    env = FormationParallelEnv(crash_mission, config=EnvConfig(terminate_on_collision=True))
    env.reset(seed=0)
    n = 0
    while env.agents:
        _, _, term, trunc, info = env.step({"robot_2": STAY, "robot_3": AHEAD, "robot_4": AHEAD})
        n += 1
    assert all(term.values()) and not any(trunc.values())
    assert info["robot_3"]["collisions"] == 1 or info["robot_4"]["collisions"] == 1
    assert n < 80 and env.results is not None and env.results.summary["complete"] is False


def test_effort_term_is_the_normalised_applied_command(serial_mission: Path) -> None:
    env = FormationEnv(serial_mission, robot=2, config=EnvConfig(error_weight=0.0, collision_penalty=0.0, effort_weight=2.0))
    env.reset(seed=0)
    env.action_space.seed(0)
    rewards = []
    done = False
    while not done:
        # Up to 1.5 times the limits: saturation, not the action, is what the term charges.
        _, r, term, trunc, _ = env.step(1.5 * env.action_space.sample())
        rewards.append(r)
        done = term or trunc
    res = env.results
    assert res is not None
    effort = (res.v[:-1, 1] / 0.5) ** 2 + (res.omega[:-1, 1] / 4.0) ** 2
    assert np.max(effort) <= 2.0 + 1e-12
    assert rewards == pytest.approx((-2.0 * effort).tolist(), rel=1e-12, abs=0)
    assert max(rewards) < 0.0


def test_time_limit_is_a_truncation(serial_mission: Path) -> None:
    env = FormationEnv(serial_mission, robot=2, config=EnvConfig(max_ticks=7))
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[2:4] for _ in range(7)]
    assert flags == [(False, False)] * 6 + [(False, True)]
    # Seven commanded ticks and the one the episode stopped at (its final pose).
    assert env.results is not None and len(env.results.t) == 8
