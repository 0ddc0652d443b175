"""``FormationEnv``: a Gymnasium environment for one learning robot in a mission's team.

    from fctl.envs import EnvConfig, FormationEnv
    env = FormationEnv("missions/paper/fig5_serial.mission", robot=2)
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    results = env.results          # the episode as fctl Results (poses, events, summary)

Robot ``robot`` (numbered from 1, a follower) is driven by the actions; the leader and every
other follower run the mission's automaton. See ``fctl.envs.episode`` for the reward and
``fctl.envs.layout`` for the observation.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from fctl.envs.config import EnvConfig
from fctl.envs.episode import (
    Episode,
    EpisodeViews,
    Source,
    action_box,
    check_render_mode,
    check_robot,
)
from fctl.envs.layout import bounds
from fctl.seeds import check_seed


class FormationEnv(EpisodeViews, gymnasium.Env[np.ndarray, np.ndarray]):
    """One follower learns; the rest of the team flies the mission's automaton."""

    metadata: dict[str, Any] = {"render_modes": [], "name": "fctl_formation_v0"}

    def __init__(
        self,
        mission: Source,
        robot: int = 2,
        overrides: Mapping[str, str] | None = None,
        config: EnvConfig | None = None,
        *,
        keep_results: bool = True,
        render_mode: str | None = None,
    ) -> None:
        check_render_mode(render_mode)
        self.render_mode = None
        self.robot = check_robot(robot)
        self._episode = Episode(mission, [self.robot - 1], overrides, config, keep_results)
        sc = self._episode.scenario
        low, high = bounds(self._episode.columns)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        # float64 so an action can carry any command the engine can, bit for bit (an automaton
        # proposal passed as the action reproduces the mission's run exactly).
        # This robot's own limits (a mixed team), and vy for a holonomic drive's robot.
        self.action_space = spaces.Box(*action_box(sc.robot_profiles()[self.robot - 1]), dtype=np.float64)
        # Seeded from the mission's seed, so unseeded resets are reproducible too.
        self._np_random, self._np_random_seed = seeding.np_random(self._episode.mission_seed)


    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: ``seed`` seeds the sensors' noise (the mission's ``seed``)."""
        if seed is not None:
            check_seed(seed)  # before Gymnasium's seeding, which takes other values
        super().reset(seed=seed)
        rows = self._episode.reset(self._episode.seed_for(seed, self.np_random))
        i = self.robot - 1
        return rows[i], self._episode.info(i)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        i = self.robot - 1
        rows, reward, terminated, truncated = self._episode.step({i: action})
        return rows[i], float(reward[i]), terminated, truncated, self._episode.info(i)

    def render(self) -> None:
        return None

    def close(self) -> None:
        self._episode.shutdown()
