"""``SpareClients``: the PyBullet client of a run that ended, emptied with ``resetSimulation``,
takes the next run of the same registry instead of a new connect, and that run writes the bytes
it writes in a client of its own, in either dynamics; the registry's owner disconnects them."""

from __future__ import annotations

from pathlib import Path

import pytest
from stack_support import Connects, assert_files_like_alone

from fctl.engine.backend import release_scenes
from fctl.engine.simulation import Simulation
from fctl.run import RunOptions, prepare_scenario
from fctl.sim import build
from fctl.sim.backend import SpareClients
from fctl.sim.quiet import import_pybullet

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "missions" / "paper" / "fig5_serial.mission"
FIG7 = ROOT / "missions" / "paper" / "fig7_switching.mission"
NOISE = (("neighbour.noise_d", "0.01"), ("obstacle.noise", "0.01"))
p = import_pybullet()

# One after another into one registry: physics (fig5's 120 Hz and 20 solver iterations, not
# PyBullet's defaults, which an emptied client is back at), kinematic fig7 with noise, then
# physics at another rate.
RUNS = (
    ("fig5_physics", FIG5, RunOptions(seed=2, dynamics="physics", duration=4.0, overrides=NOISE)),
    ("fig7_kinematic", FIG7, RunOptions(seed=1, dynamics="kinematic", duration=30.0, overrides=NOISE)),
    ("fig5_physics_200hz", FIG5, RunOptions(seed=3, dynamics="physics", duration=4.0, overrides=(("rates.physics", "200Hz"), *NOISE))),
)


def _runs(out: Path) -> list[Simulation]:
    return [Simulation(prepare_scenario(path, options)[1], out_dir=out / name, keep_arrays=False) for name, path, options in RUNS]


@pytest.fixture
def connects(monkeypatch: pytest.MonkeyPatch) -> Connects:
    return Connects(monkeypatch)


def test_runs_built_into_an_emptied_client_write_what_they_write_alone(tmp_path: Path, connects: Connects) -> None:
    alone = _runs(tmp_path / "alone")
    for sim in alone:
        sim.run()
    scenes: dict[object, object] = {}
    for sim in _runs(tmp_path / "reused"):
        sim.share_scenes(scenes)
        connects.during(sim.run)
    assert_files_like_alone(alone, tmp_path / "reused")
    assert len(connects.made) == 1  # the first run's client took the other two
    assert len(connects.live) == 1  # kept spare for a next run
    release_scenes(scenes)
    assert not connects.live


def test_an_emptied_client_has_no_bodies_and_forgets_connects_settings() -> None:
    # Why a spare is configured again before a build: resetSimulation puts the solver's
    # iterations and gravity back at PyBullet's defaults (it keeps the time step).
    spares = SpareClients()
    client = build.connect(1 / 120, 20)
    build.build_scene(client, *_fig5_scene())
    assert spares.park(client)
    assert spares.take() == client and spares.take() is None
    params = p.getPhysicsEngineParameters(physicsClientId=client)
    assert params["numSolverIterations"] == 50 and params["gravityAccelerationZ"] == 0.0
    assert p.getNumBodies(physicsClientId=client) == 0
    p.disconnect(physicsClientId=client)


def _fig5_scene() -> tuple[object, ...]:
    _, sc = prepare_scenario(FIG5, RunOptions(dynamics="physics"))
    return sc.world, sc.robot, sc.team.poses, False


def test_a_registry_keeps_at_most_two_and_disconnects_them_on_close(connects: Connects) -> None:
    spares = SpareClients()
    clients = connects.during(lambda: [build.connect(1 / 240, 10) for _ in range(3)])
    kept = [spares.park(c) for c in clients]
    assert kept == [True, True, False]  # the caller disconnects the third
    p.disconnect(physicsClientId=clients[2])
    assert connects.live == set(clients[:2])
    spares.close()
    assert not connects.live
    assert not spares.park(connects.during(lambda: build.connect(1 / 240, 10)))  # closed: keeps none
    p.disconnect(physicsClientId=connects.made[-1])


def test_a_client_that_cannot_be_emptied_is_not_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    spares = SpareClients()
    client = build.connect(1 / 240, 10)

    def refuse(**kwargs: object) -> None:
        raise p.error("not now")

    monkeypatch.setattr(p, "resetSimulation", refuse)
    assert not spares.park(client)  # the caller disconnects it, as without a registry
    assert spares.take() is None
    p.disconnect(physicsClientId=client)
