"""A group's kinematic members that build the same scene share one PyBullet client
(``PyBulletBackend.share``): one connect and one load per scene and start poses, every member's
files the bytes it writes alone, stacked or stepped each, and the client closed with its last
member."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from stack_support import Connects, assert_files_like_alone

from fctl.engine.backend import release_scenes
from fctl.engine.group import SimulationGroup
from fctl.engine.simulation import Simulation
from fctl.run import RunOptions, prepare_scenario
from fctl.sim.quiet import import_pybullet

ROOT = Path(__file__).resolve().parents[2]
FIG7 = ROOT / "missions" / "paper" / "fig7_switching.mission"
NOISE = (("neighbour.noise_d", "0.01"), ("obstacle.noise", "0.01"))


@pytest.fixture
def connects(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The clients build.connect made while the test ran."""
    counted = Connects(monkeypatch)
    counted.counting = True
    return counted.made


def _members(out: Path, shifted: tuple[int, ...] = (), alpha: tuple[str, ...] = ("0.2", "0.3")) -> list[Simulation]:
    """fig7 with noise, a gain and seeds swept; the members in ``shifted`` start 0.2 m to the left."""
    sims = []
    for value in alpha:
        for seed in (0, 1):
            _, sc = prepare_scenario(FIG7, RunOptions(seed=seed, dynamics="kinematic", duration=20.0, overrides=(("alpha_s", value), *NOISE)))
            if len(sims) in shifted:
                poses = tuple((x, y + 0.2, th) for x, y, th in sc.team.poses)
                sc = dataclasses.replace(sc, team=dataclasses.replace(sc.team, poses=poses))
            sims.append(Simulation(sc, out_dir=out / f"m{len(sims)}", keep_arrays=False))
    return sims


def _assert_like_alone(make, tmp_path: Path, connects: list[int]) -> tuple[SimulationGroup, int]:  # type: ignore[no-untyped-def]
    alone = make(tmp_path / "alone")
    for sim in alone:
        sim.run()
    before = len(connects)
    group = SimulationGroup(make(tmp_path / "group"))
    outcomes = group.run()
    assert not any(isinstance(o, BaseException) for o in outcomes)
    assert_files_like_alone(alone, tmp_path / "group")
    return group, len(connects) - before


def test_members_of_one_scene_share_one_client_and_write_what_they_write_alone(tmp_path: Path, connects: list[int]) -> None:
    group, made = _assert_like_alone(_members, tmp_path, connects)
    assert group.tick == "stacked"
    assert made == 1


def test_members_starting_elsewhere_build_their_own_scene(tmp_path: Path, connects: list[int]) -> None:
    group, made = _assert_like_alone(lambda out: _members(out, shifted=(1, 2)), tmp_path, connects)
    # Members 0 and 3 share the first scene; 1 and 2 start where the first holds nobody's
    # start, so 1 loads a second scene (at its start) and 2 shares it.
    assert made == 2


def test_members_stepped_each_share_the_client_too(tmp_path: Path, connects: list[int]) -> None:
    def make(out: Path) -> list[Simulation]:
        sims = _members(out, alpha=("0.2",))
        # A member of another length: not stackable, so every member takes its own tick.
        _, sc = prepare_scenario(FIG7, RunOptions(seed=2, dynamics="kinematic", duration=15.0, overrides=NOISE))
        return [*sims, Simulation(sc, out_dir=out / "other", keep_arrays=False)]

    group, made = _assert_like_alone(make, tmp_path, connects)
    assert group.tick.startswith("each")
    assert made == 1


def test_the_client_is_emptied_with_its_last_member_and_closed_with_the_registry(tmp_path: Path, connects: list[int]) -> None:
    p = import_pybullet()
    scenes: dict[str, list[object]] = {}
    sims = _members(tmp_path, alpha=("0.2",))
    for sim in sims:
        sim.share_scenes(scenes)  # type: ignore[arg-type]
        sim.reset()
    (client,) = set(connects)
    sims[0].release(abort=True)
    assert p.getNumBodies(physicsClientId=client) > 0
    sims[1].release(abort=True)
    # Kept for the registry's next member, empty (fctl.sim.backend.SpareClients).
    assert p.isConnected(physicsClientId=client) and p.getNumBodies(physicsClientId=client) == 0
    again = _members(tmp_path / "again", alpha=("0.2",))[0]
    again.share_scenes(scenes)  # type: ignore[arg-type]
    again.reset()
    assert len(connects) == 1 and again.backend.client == client  # type: ignore[union-attr]
    again.release(abort=True)
    release_scenes(scenes)
    assert not p.isConnected(physicsClientId=client)
