"""The compiled path agrees with the numpy one: every shipped mission, both dynamics, byte for byte.

Each mission runs twice in this process, once with ``FCTL_KERNEL=numpy`` semantics and once with
the numba twins (``fctl.fast.using``), through ``run_mission`` as ``fctl run`` calls it; the run
directories must hold the same bytes (trajectory.csv, events.jsonl, summary.json but its wall
time). Kinematic runs are whole missions; physics runs are their first 30 s (past every mission's
first switch, obstacle and outage), to keep the suite short. Grouped batches run the twins
through the stacked kernel: tests/batch/test_grouped.py checks them byte for byte against runs
alone on the installed path, and ``test_grouped_sweep_on_both_paths`` below on both.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("numba")

from swarm_support import runnable  # noqa: E402

from fctl import fast  # noqa: E402
from fctl.results.files import trajectory_file  # noqa: E402
from fctl.run import RunOptions, run_mission  # noqa: E402

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
# thousand_platoons is 1000 robots: its kinematic window is shorter (it is the same code).
FILES = runnable(sorted(MISSIONS.rglob("*.mission")))
WINDOW = {"kinematic": None, "physics": 30.0}  # s; None: the mission's own duration
LARGE = {"thousand_platoons.mission": 3.0}


def _run(path: Path, out: Path, kind: str, dynamics: str) -> dict[str, bytes]:
    """One run's files on ``kind``'s path (summary.json without its wall time)."""
    duration = LARGE.get(path.name, WINDOW[dynamics])
    with fast.using(kind):
        # Physics is PyBullet's: a mission on the native world runs there in physics.
        simulator = "pybullet" if dynamics == "physics" else None
        outcome = run_mission(path, RunOptions(out_dir=out, plots=False, dynamics=dynamics, duration=duration, simulator=simulator))
    assert outcome.kind in ("ok", "expectation_failed"), outcome.message  # cut short, it may fail one
    summary = json.loads((out / "summary.json").read_text())
    summary.pop("wall_time", None)
    return {
        "trajectory": trajectory_file(out).read_bytes(),  # .csv, or .parquet as a mission may log
        "events.jsonl": (out / "events.jsonl").read_bytes(),
        "summary.json": json.dumps(summary, sort_keys=True).encode(),
    }


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(MISSIONS)) for p in FILES])
def test_numba_twins_give_the_numpy_run(path: Path, dynamics: str, tmp_path: Path) -> None:
    if dynamics == "physics" and path.name in LARGE:
        pytest.skip("1000 robots in physics: minutes per run; the physics path is the same code at N = 4..128")
    reference = _run(path, tmp_path / "numpy", "numpy", dynamics)
    compiled = _run(path, tmp_path / "numba", "numba", dynamics)
    assert len(reference["trajectory"]) > 1000
    for name, data in reference.items():
        assert compiled[name] == data, f"{name} differs between the numpy and the numba path"


def test_grouped_sweep_on_both_paths(tmp_path: Path) -> None:
    """A stacked group (what fctl batch --group runs) on the numba path writes the numpy path's
    files: fig6b (obstacles, switching) over three seeds and two gains, 30 s."""
    from fctl.dsl import compile_mission
    from fctl.engine.group import SimulationGroup
    from fctl.engine.simulation import Simulation

    mission = MISSIONS / "paper" / "fig6b.mission"
    files: dict[str, list[bytes]] = {}
    for kind in ("numpy", "numba"):
        with fast.using(kind):
            sims = []
            for seed in (1, 2, 3):
                for k in ("0.4", "0.6"):
                    sc = compile_mission(mission, {"seed": str(seed), "serial.k": k, "duration": "30", "dynamics": "kinematic"}).scenario
                    sims.append(Simulation(sc, out_dir=tmp_path / kind / f"{seed}-{k}", keep_arrays=False))
            group = SimulationGroup(sims)
            group.run()
            assert group.tick == "stacked"
            files[kind] = [
                (tmp_path / kind / f"{seed}-{k}" / name).read_bytes()
                for seed in (1, 2, 3) for k in ("0.4", "0.6") for name in ("trajectory.csv", "events.jsonl")
            ]  # fmt: skip
    assert files["numpy"] == files["numba"]
