"""A vector env's kinematic members share one PyBullet client per scene
(``Simulation.share_scenes``): one connect for the members that start an episode together, a
client of its own for a member reset alone while the others have moved, the clients of ended
episodes emptied and built into again (``SpareClients``), every value that of Gymnasium's own
vectoriser over single environments, and every client closed with the env."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402
from stack_support import Connects  # noqa: E402
from vector_support import SHORT, same  # noqa: E402

from fctl.envs import FormationEnv, FormationVectorEnv  # noqa: E402


@pytest.fixture
def connects(monkeypatch: pytest.MonkeyPatch) -> Connects:
    return Connects(monkeypatch)


def _pair(mission: Path, m: int, mode: AutoresetMode) -> tuple[FormationVectorEnv, SyncVectorEnv]:
    ours = FormationVectorEnv(mission, num_envs=m, robot=3, config=SHORT, autoreset_mode=mode)
    ref = SyncVectorEnv([lambda: FormationEnv(mission, robot=3, config=SHORT)] * m, autoreset_mode=mode)
    return ours, ref


def test_members_starting_together_connect_once(serial_mission: Path, connects: Connects) -> None:
    # One connect for the first episode; every later one is built into the client the last
    # emptied (the members end together, so the last of them to close leaves it spare).
    m = 4
    ours, ref = _pair(serial_mission, m, AutoresetMode.SAME_STEP)
    assert same(connects.during(lambda: ours.reset(seed=3)), ref.reset(seed=3))
    rng = np.random.default_rng(2)
    for step in range(21):  # episodes of 7 steps: every member ends and restarts at 7, 14, 21
        actions = rng.uniform(-0.6, 0.6, (m, 2))
        assert same(connects.during(lambda a=actions: ours.step(a)), ref.step(actions)), step
    assert len(connects.made) == 1
    ours.close()
    ref.close()
    assert not connects.live


def test_a_member_reset_alone_builds_its_own_scene(serial_mission: Path, connects: Connects) -> None:
    # Mid-episode the shared bodies hold the others' poses, not the start a member senses its
    # first tick from: a member reset alone loads a scene of its own; two reset together share one.
    m = 3
    ours, ref = _pair(serial_mission, m, AutoresetMode.DISABLED)
    rng = np.random.default_rng(5)

    def steps(count: int) -> None:
        for _ in range(count):
            actions = rng.uniform(-0.6, 0.6, (m, 2))
            assert same(connects.during(lambda a=actions: ours.step(a)), ref.step(actions))

    def reset(*members: int) -> None:
        mask = np.isin(np.arange(m), members)
        assert same(connects.during(lambda: ours.reset(options={"reset_mask": mask})), ref.reset(options={"reset_mask": mask.copy()}))

    assert same(connects.during(lambda: ours.reset(seed=8)), ref.reset(seed=8))
    steps(3)
    reset(2)
    assert len(connects.made) == 2
    steps(1)
    reset(0, 1)
    # Member 0 loads a third scene and member 1 shares it; the first scene's last users left
    # it, so its client is kept spare.
    assert len(connects.made) == 3 and len(connects.live) == 3
    steps(1)
    reset(2)  # its scene's last user: it builds into that client again, or the spare
    assert len(connects.made) == 3
    steps(3)
    ours.close()
    ref.close()
    assert not connects.live
