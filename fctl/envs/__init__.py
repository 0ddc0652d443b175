"""Gymnasium and PettingZoo environments over fctl missions (the optional ``rl`` extra).

    pip install 'fctl[rl]'

- ``FormationParallelEnv(mission)``: PettingZoo ``ParallelEnv``; every follower is an agent.
- ``FormationEnv(mission, robot=2)``: Gymnasium ``Env``; one follower learns, the rest of the
  team runs the mission's automaton.
- ``EnvConfig``: observation contents, reward weights, episode length.

Both act through ``fctl.Simulation``: an action is a (v, omega) command saturated by the robot
profile's limits exactly as the automaton's commands are. docs/envs.md has the layout tables.
"""

from __future__ import annotations

# Imported first, so a missing extra reads as one clear message rather than an ImportError
# from deep inside a module.
try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as err:
    raise ImportError(
        f"fctl.envs needs the 'rl' extra ({err.name or 'gymnasium/pettingzoo'} is not installed): "
        "pip install 'fctl[rl]'"
    ) from err

from fctl.envs.config import EnvConfig  # noqa: E402
from fctl.envs.parallel import FormationParallelEnv, agent_name  # noqa: E402
from fctl.envs.single import FormationEnv  # noqa: E402

__all__ = ["EnvConfig", "FormationEnv", "FormationParallelEnv", "agent_name"]
