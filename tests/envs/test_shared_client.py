"""A vector env's kinematic members share one PyBullet client per scene
(``Simulation.share_scenes``): one connect for the members that start an episode together, a
client of its own for a member reset alone while the others have moved, every value that of
Gymnasium's own vectoriser over single environments, and every client closed with the env."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402
from vector_support import SHORT, same  # noqa: E402

from fctl.envs import FormationEnv, FormationVectorEnv  # noqa: E402
from fctl.sim import build  # noqa: E402
from fctl.sim.quiet import import_pybullet  # noqa: E402

p = import_pybullet()


class Connects:
    """The clients ``build.connect`` made while ``counting`` (the reference env's are not ours),
    and those of them still connected (PyBullet reuses a closed client's id)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.made: list[int] = []
        self.live: set[int] = set()
        self.counting = False
        real, disconnect = build.connect, p.disconnect

        def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
            client = real(*args, **kwargs)
            if self.counting:
                self.made.append(client)
                self.live.add(client)
            return client

        def closed(*args, **kwargs):  # type: ignore[no-untyped-def]
            self.live.discard(kwargs.get("physicsClientId", args[0] if args else 0))
            return disconnect(*args, **kwargs)

        monkeypatch.setattr(build, "connect", counted)
        monkeypatch.setattr(p, "disconnect", closed)

    def during(self, call):  # type: ignore[no-untyped-def]
        self.counting = True
        try:
            return call()
        finally:
            self.counting = False


@pytest.fixture
def connects(monkeypatch: pytest.MonkeyPatch) -> Connects:
    return Connects(monkeypatch)


def _pair(mission: Path, m: int, mode: AutoresetMode) -> tuple[FormationVectorEnv, SyncVectorEnv]:
    ours = FormationVectorEnv(mission, num_envs=m, robot=3, config=SHORT, autoreset_mode=mode)
    ref = SyncVectorEnv(
        [lambda: FormationEnv(mission, robot=3, config=SHORT)] * m, autoreset_mode=mode
    )
    return ours, ref


def test_members_starting_together_connect_once_per_episode(
    serial_mission: Path, connects: Connects
) -> None:
    m = 4
    ours, ref = _pair(serial_mission, m, AutoresetMode.SAME_STEP)
    assert same(connects.during(lambda: ours.reset(seed=3)), ref.reset(seed=3))
    assert len(connects.made) == 1
    rng = np.random.default_rng(2)
    for step in range(21):  # episodes of 7 steps: every member ends and restarts at 7, 14, 21
        actions = rng.uniform(-0.6, 0.6, (m, 2))
        got = connects.during(lambda a=actions: ours.step(a))
        assert same(got, ref.step(actions)), step
        assert len(connects.made) == 1 + (step + 1) // 7, step
    ours.close()
    ref.close()
    assert not connects.live


def test_a_member_reset_alone_builds_its_own_scene(
    serial_mission: Path, connects: Connects
) -> None:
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
        assert same(
            connects.during(lambda: ours.reset(options={"reset_mask": mask})),
            ref.reset(options={"reset_mask": mask.copy()}),
        )

    assert same(connects.during(lambda: ours.reset(seed=8)), ref.reset(seed=8))
    steps(3)
    reset(2)
    assert len(connects.made) == 2
    steps(1)
    reset(0, 1)
    assert len(connects.made) == 3
    # Members 0 and 1 were the first scene's last users: it closed with them.
    assert connects.live == set(connects.made[1:])
    steps(3)
    ours.close()
    ref.close()
    assert not connects.live
