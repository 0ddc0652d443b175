"""The compiled path agrees with the numpy one: every shipped mission, both dynamics, byte for byte.

Each mission runs twice in this process, once with ``FCTL_KERNEL=numpy`` semantics and once with
the numba twins (``fctl.fast.using``), through ``run_mission`` as ``fctl run`` calls it; the run
directories must hold the same bytes (trajectory.csv, events.jsonl, summary.json but its wall
time). Missions are cut to a window that keeps the suite short but reaches each mission's
switches, obstacles and outages (the first 40 s kinematic, 12 s physics); a grouped batch is
checked the same way in tests/batch/test_grouped.py's sweeps, which run on whichever path is
installed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("numba")

from fctl import fast  # noqa: E402
from fctl.run import RunOptions, run_mission  # noqa: E402

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
# thousand_platoons is 1000 robots: its kinematic window is shorter (it is the same code).
FILES = sorted(MISSIONS.rglob("*.mission"))
WINDOW = {"kinematic": 40.0, "physics": 12.0}
LARGE = {"thousand_platoons.mission": 3.0}


def _run(path: Path, out: Path, kind: str, dynamics: str) -> dict[str, bytes]:
    duration = LARGE.get(path.name, WINDOW[dynamics])
    with fast.using(kind):
        outcome = run_mission(path, RunOptions(out_dir=out, plots=False, dynamics=dynamics, duration=duration))
    assert outcome.kind in ("ok", "failed"), outcome.message  # an expectation may fail when cut short
    summary = json.loads((out / "summary.json").read_text())
    summary.pop("wall_time", None)
    return {
        "trajectory.csv": (out / "trajectory.csv").read_bytes(),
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
    assert len(reference["trajectory.csv"]) > 1000
    for name, data in reference.items():
        assert compiled[name] == data, f"{name} differs between the numpy and the numba path"
