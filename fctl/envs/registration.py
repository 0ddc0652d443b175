"""``fctl/Formation-v0`` in Gymnasium's registry, by lazy entry points.

    import fctl.envs   # or: gymnasium.make("fctl.envs:fctl/Formation-v0", ...)
    env = gymnasium.make("fctl/Formation-v0", mission="missions/paper/fig5_serial.mission")
    envs = gymnasium.make_vec("fctl/Formation-v0", num_envs=16, mission=...,
                              vectorization_mode="vector_entry_point")

The entry points are strings, so registering imports neither environment module. Gymnasium 1.x
has no plug-in entry-point group (0.x's ``gymnasium.envs`` group was dropped with
``load_plugin_envs``): the id is known once ``fctl.envs`` is imported, which the
``"fctl.envs:"`` prefix of an id does inside ``gymnasium.make``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

ENV_ID = "fctl/Formation-v0"


def register_envs() -> None:
    """Register ``fctl/Formation-v0`` unless it is (importing again must not warn)."""
    if ENV_ID in registry:
        return
    # No max_episode_steps: an episode's length is the mission's (or EnvConfig.max_ticks), and
    # the env truncates it itself; a TimeLimit wrapper would cut it without the env knowing.
    register(
        id=ENV_ID,
        entry_point="fctl.envs.single:FormationEnv",
        vector_entry_point="fctl.envs.vector:FormationVectorEnv",
    )
