"""``FormationParallelEnv``: a PettingZoo parallel environment over any mission.

    from fctl.envs import FormationParallelEnv
    env = FormationParallelEnv("missions/paper/fig7_switching.mission")
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {agent: policy(observations[agent]) for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

The agents are the follower robots, ``"robot_2"`` ... ``"robot_N"`` (fctl numbers robots from 1;
robot 1 leads on the mission's reference). An agent left out of ``actions`` runs the mission's
automaton for that tick. The episode ends for every agent at once: truncated at the time limit,
terminated by a collision only when ``EnvConfig.terminate_on_collision`` is set.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from fctl.envs.config import EnvConfig
from fctl.envs.episode import Episode, EpisodeViews, Source, action_box, check_render_mode
from fctl.envs.layout import bounds
from fctl.errors import ParameterError
from fctl.seeds import check_seed

AgentID = str


def agent_name(robot: int) -> AgentID:
    """The agent of robot ``robot`` (numbered from 1)."""
    return f"robot_{robot}"


class FormationParallelEnv(EpisodeViews, ParallelEnv[AgentID, np.ndarray, np.ndarray]):
    """Every follower of a mission is an agent acting on its own sensor readings."""

    metadata: dict[str, Any] = {"render_modes": [], "name": "fctl_formation_v0"}

    def __init__(
        self,
        mission: Source,
        overrides: Mapping[str, str] | None = None,
        config: EnvConfig | None = None,
        *,
        keep_results: bool = True,
        render_mode: str | None = None,
    ) -> None:
        check_render_mode(render_mode)
        self.render_mode = None
        self._episode = Episode(mission, None, overrides, config, keep_results)
        sc = self._episode.scenario
        self._robots = {agent_name(int(i) + 1): int(i) for i in self._episode.learners}
        self.possible_agents: list[AgentID] = list(self._robots)
        self.agents: list[AgentID] = []
        low, high = bounds(self._episode.columns)
        # One space object per agent, built once: PettingZoo requires the same object every call
        # (seeding a space must stick). Actions are float64 so an automaton proposal passes
        # through bit for bit.
        self._observation_spaces = {a: spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents}
        # Each robot's own limits (a mixed team's differ).
        own = sc.robot_profiles()
        self._action_spaces = {a: spaces.Box(*action_box(own[i]), dtype=np.float64) for a, i in self._robots.items()}
        # Seeded from the mission's seed, so unseeded resets are reproducible too.
        self._rng = np.random.default_rng(self._episode.mission_seed)

    def observation_space(self, agent: AgentID) -> spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: AgentID) -> spaces.Box:
        return self._action_spaces[agent]


    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[AgentID, np.ndarray], dict[AgentID, dict[str, Any]]]:
        """Start an episode: ``seed`` seeds the sensors' noise (the mission's ``seed``)."""
        if seed is not None:
            self._rng = np.random.default_rng(check_seed(seed))
        rows = self._episode.reset(self._episode.seed_for(seed, self._rng))
        self.agents = list(self.possible_agents)
        return self._per_agent(rows), {a: self._episode.info(i) for a, i in self._robots.items()}

    def step(self, actions: Mapping[AgentID, Any]) -> tuple[
        dict[AgentID, np.ndarray],
        dict[AgentID, float],
        dict[AgentID, bool],
        dict[AgentID, bool],
        dict[AgentID, dict[str, Any]],
    ]:
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise ParameterError("actions", f"no live agent {unknown[0]!r}: the agents are {self.agents}")
        live = list(self.agents)
        rows, reward, terminated, truncated = self._episode.step({self._robots[a]: act for a, act in actions.items()})
        if terminated or truncated:
            self.agents = []
        return (
            {a: rows[self._robots[a]] for a in live},
            {a: float(reward[self._robots[a]]) for a in live},
            dict.fromkeys(live, terminated),
            dict.fromkeys(live, truncated),
            {a: self._episode.info(self._robots[a]) for a in live},
        )

    def _per_agent(self, rows: np.ndarray) -> dict[AgentID, np.ndarray]:
        return {a: rows[i] for a, i in self._robots.items()}

    def render(self) -> None:
        return None

    def close(self) -> None:
        self._episode.shutdown()
