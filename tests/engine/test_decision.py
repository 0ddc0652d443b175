"""The compiled decision (fctl.engine.decision, ``fctl.fast.decide.decide_tick``) decides what
the numpy path decides, byte for byte, on the paths the shipped missions do not all take: a
leader that avoids (its row blended with its avoidance term), an avoidance band, a ramp, a
switch, and ticks where the lost-target policy sends the tick back to Python; and it steps aside
for a mission it cannot compile. Every shipped mission runs on it in
tests/fast/test_kernel_agreement.py."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("numba")

import fctl  # noqa: E402
from fctl import fast  # noqa: E402
from fctl.engine import Simulation  # noqa: E402
from fctl.engine.decision import DecisionTables  # noqa: E402
from fctl.engine.kernel import TickKernel  # noqa: E402

# Three robots in a column driving at a long wall: the leader avoids it on its own sensor
# (``leader avoids``), with a band, and switches to a mode that ramps its set-point.
WALL = """mission wall_column
world long_wall
robot diffdrive
team 3 column spacing=0.8 origin=(0, 2.5) heading=-60deg
leader v=0.1 omega=0
leader avoids
duration 100s
neighbour range=3 fov=90deg
obstacle rays=16 fov=180deg range=1
mode track: serial d0=0.8 beta0=0deg k=0.5
mode dodge: blend alpha_s=0.5 beta_a=1 of avoid k1=0.1 k2=0.5 band=5cm, serial d0=0.8 beta0=0deg -> 30deg over 5s k=0.5
track -> dodge when obstacle within 0.8
dodge -> track when clear of 0.8 for 2s
"""


def _run(path: Path, out: Path, kind: str, counts: dict[str, int], monkeypatch: pytest.MonkeyPatch) -> dict[str, bytes]:
    decide = TickKernel._decide_compiled

    def counted(self: TickKernel, t: float, poses: Any) -> Any:
        proposal = decide(self, t, poses)
        counts["compiled" if proposal is not None else "python"] += 1
        return proposal

    monkeypatch.setattr(TickKernel, "_decide_compiled", counted)
    with fast.using(kind):
        sc = fctl.compile(path, {"dynamics": "kinematic"}).scenario
        Simulation(sc, out_dir=out, keep_arrays=False).run()
    summary = json.loads((out / "summary.json").read_text())
    summary.pop("wall_time", None)
    return {
        "trajectory.csv": (out / "trajectory.csv").read_bytes(),
        "events.jsonl": (out / "events.jsonl").read_bytes(),
        "summary.json": json.dumps(summary, sort_keys=True).encode(),
    }


@pytest.mark.parametrize(
    "extra",
    ["", "robot 2: neighbour outage=20s..30s\n"],
    ids=["leader-avoids-band-ramp", "lost-target-ticks"],
)
def test_the_compiled_decision_gives_the_numpy_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, extra: str) -> None:
    path = tmp_path / "wall.mission"
    path.write_text(WALL + extra)
    counts = {"compiled": 0, "python": 0}
    reference = _run(path, tmp_path / "numpy", "numpy", counts, monkeypatch)
    assert counts == {"compiled": 0, "python": 0}  # the numpy path never asks
    compiled = _run(path, tmp_path / "numba", "numba", counts, monkeypatch)
    for name, data in reference.items():
        assert compiled[name] == data, f"{name} differs between the numpy path and the compiled decision"
    rows = reference["trajectory.csv"].decode().splitlines()
    leader_dodging = [r for r in rows[1:] if r.split(",")[1] == "1" and ",dodge," in r]
    assert len(leader_dodging) > 100  # the leader's avoidance blend was decided
    transitions = reference["events.jsonl"].count(b'"transition"')
    assert transitions >= 2
    # Every tick but the switches' own went through the compiled call, those of the outage
    # (robot 2's target lost: its command scaled) through Python.
    if extra:
        assert b'"target_lost"' in reference["events.jsonl"]
        assert counts["python"] > 100 + transitions
    else:
        assert counts["python"] == 0
    assert counts["compiled"] > 1500


@pytest.mark.parametrize(
    "extra",
    [
        "follows 2 -> 1, 3 -> 2 beta0=10deg\n",  # a per-link set-point: a parameter of its own
        "robot 3: serial k=0.9\n",  # a per-robot gain
    ],
    ids=["per-link-set-point", "per-robot-gain"],
)
def test_a_mission_it_cannot_compile_decides_in_python(tmp_path: Path, extra: str) -> None:
    path = tmp_path / "own.mission"
    path.write_text(WALL.replace("duration 100s", "duration 2s") + extra)
    with fast.using("numba"):
        sc = fctl.compile(path, {"dynamics": "kinematic"}).scenario
        sim = Simulation(sc, keep_arrays=False)
        sim.reset()
        assert DecisionTables.of(sim.kernel, 1.0) is None
        sim.close()
    # ... while the same mission without them has its tables.
    path.write_text(WALL.replace("duration 100s", "duration 2s"))
    with fast.using("numba"):
        sim = Simulation(fctl.compile(path, {"dynamics": "kinematic"}).scenario, keep_arrays=False)
        sim.reset()
        assert DecisionTables.of(sim.kernel, 1.0) is not None
        sim.close()
