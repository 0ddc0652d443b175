"""Gymnasium and PettingZoo environments over fctl missions (the optional ``rl`` extra).

    pip install 'fctl[rl]'

- ``FormationParallelEnv(mission)``: PettingZoo ``ParallelEnv``; every follower is an agent.
- ``FormationEnv(mission, robot=2)``: Gymnasium ``Env``; one follower learns, the rest of the
  team runs the mission's automaton.
- ``FormationVectorEnv(mission, num_envs=M)``: Gymnasium ``VectorEnv``, M members of
  ``FormationEnv`` (one mission, or M overrides and/or seeds) with Gymnasium's autoreset.
- ``FormationVectorParallelEnv(mission, num_envs=M)``: the same for ``FormationParallelEnv``,
  every value carrying the M members first.
- ``EnvConfig``: observation contents, reward weights, episode length.

Importing this package registers ``fctl/Formation-v0`` with Gymnasium (``gymnasium.make`` and
``gymnasium.make_vec``); ``gymnasium.make("fctl.envs:fctl/Formation-v0", ...)`` imports it first.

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
from fctl.envs.registration import ENV_ID, register_envs  # noqa: E402
from fctl.envs.single import FormationEnv  # noqa: E402
from fctl.envs.vector import FormationVectorEnv  # noqa: E402
from fctl.envs.vector_parallel import FormationVectorParallelEnv  # noqa: E402

register_envs()

__all__ = [
    "ENV_ID",
    "EnvConfig",
    "FormationEnv",
    "FormationParallelEnv",
    "FormationVectorEnv",
    "FormationVectorParallelEnv",
    "agent_name",
]
