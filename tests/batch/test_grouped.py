"""Runs stepped together in one process (``--group``) write exactly what they write alone.

The mission has obstacles in sensor range (rays, hits, the contour angle, clearances), sensor
noise on both sensors (every random stream), a mode switch on an obstacle guard (the automaton),
and a sweep of a gain and seeds, in both dynamics. Every run is made once alone (``group=1``, a
process per run, the path every batch took before groups) and once in a group, and every file
is compared byte for byte, except summary.json's ``wall_time`` (the machine's time, not the
run's) and the records' timings and group columns.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from fctl.batch import plan_batch, run_batch

WORLD = """\
name: pillars
ground: true
boxes:
  - {center: [2.2, 0.5], size: [0.4, 0.4, 0.5], yaw: 0.3}
  - {center: [1.6, -1.9], size: [0.6, 0.3, 0.5], yaw: 0}
starts:
  R1: [0.0, 0.0, 0.0]
  R2: [-0.8, -0.3, 0.1]
  R3: [-1.5, 0.2, -0.2]
  R4: [-2.3, -0.4, 0.0]
"""

MISSION = """\
mission lockstep
world pillars
team starts R1, R2, R3, R4
duration 4s
seed 0
leader v=0.4 omega=0.1
neighbour range=3 fov=240deg noise_d=0.01 noise_beta=1deg noise_gamma=0.5deg
obstacle rays=16 fov=180deg range=1.5 noise=0.01
mode track: serial d0=0.8 beta0=0deg k=0.5
mode dodge: blend alpha_s=0.4 beta_a=1 of avoid k1=0.1 k2=0.5, serial d0=0.8 beta0=0deg k=0.5
track -> dodge when obstacle within 0.9
dodge -> track when clear of 0.9 for 0.5s
"""

# Columns that measure the machine or the grouping, not the run.
NOT_COMPARED = {"run_wall_time", "wall_time", "group", "group_size"}


@pytest.fixture
def mission(tmp_path: Path) -> Path:
    (tmp_path / "pillars.yaml").write_text(WORLD)
    path = tmp_path / "lockstep.mission"
    path.write_text(MISSION)
    return path


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if k not in NOT_COMPARED} for r in csv.DictReader(fh)]


def summary(path: Path) -> dict[str, object]:
    data = json.loads(path.read_text())
    data.pop("wall_time")  # the only field that measures the machine
    return data


def assert_same_runs(specs: list, alone: Path, grouped: Path) -> None:
    for spec in specs:
        a, b = alone / spec.run_id, grouped / spec.run_id
        for name in ("trajectory.csv", "events.jsonl", "scene.json"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), f"{spec.run_id}/{name} differs"
        assert summary(a / "summary.json") == summary(b / "summary.json"), spec.run_id


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_grouped_runs_are_byte_identical_to_runs_alone(mission: Path, tmp_path: Path, dynamics: str) -> None:
    specs = plan_batch([mission], {"serial.k": ["0.4", "0.9"]}, (0, 1, 2), dynamics=dynamics, plots=False)
    alone = run_batch(specs, tmp_path / "alone", jobs=2, group=1, aggregate_plots=False)
    grouped = run_batch(specs, tmp_path / "grouped", jobs=1, group=6, aggregate_plots=False)
    assert [r.group_size for r in alone.records] == [1] * 6
    assert [r.group_size for r in grouped.records] == [6] * 6
    assert [r.status for r in grouped.records] == [r.status for r in alone.records]
    assert_same_runs(specs, tmp_path / "alone", tmp_path / "grouped")
    # The run really met the obstacles and the noise: switches and obstacle clearances.
    events = (tmp_path / "grouped" / specs[0].run_id / "events.jsonl").read_text()
    assert '"to": "dodge"' in events
    assert rows(alone.results_csv) == rows(grouped.results_csv)
    # Kinematic groups of this sweep are one kernel call per tick; physics steps each member.
    tick = json.loads((tmp_path / "grouped" / specs[0].run_id / "run.json").read_text())["group_tick"]
    assert tick == ("stacked" if dynamics == "kinematic" else "each (physics dynamics)")
    with grouped.results_csv.open(newline="") as fh:
        got = list(csv.DictReader(fh))
    assert {r["group"] for r in got} == {"0"} and {r["group_size"] for r in got} == {"6"}


def test_groups_are_split_over_the_jobs_and_reused_like_single_runs(mission: Path, tmp_path: Path) -> None:
    specs = plan_batch([mission], {"serial.k": ["0.4", "0.9"]}, (0, 1), dynamics="kinematic", plots=False)
    first = run_batch(specs, tmp_path / "out", jobs=2, group=32, aggregate_plots=False)
    assert [r.group_size for r in first.records] == [2] * 4  # 4 runs over 2 jobs
    assert len({r.group for r in first.records}) == 2
    again = run_batch(specs, tmp_path / "out", jobs=2, group=32, aggregate_plots=False)
    assert again.reused == 4


RAISING_LAW = """\
import numpy as np
from fctl.registry import Param, register_law

@register_law("brittle", slot="serial", params={"fail_at": Param(0.0, "time", "nonnegative", "")})
def brittle(x, p):
    if x.t >= 1.0 and float(p["fail_at"][0]) > 0:
        raise RuntimeError("brittle law gave up")
    return np.full(len(x.d), 0.1), np.zeros(len(x.d))
"""


def test_a_run_whose_law_raises_fails_alone_and_leaves_its_group_intact(tmp_path: Path) -> None:
    (tmp_path / "brittle.py").write_text(RAISING_LAW)
    mission = tmp_path / "brittle.mission"
    mission.write_text('use "brittle.py"\nmission brittle\nduration 3s\nbrittle fail_at=0\n')
    specs = plan_batch([mission], {"brittle.fail_at": ["0", "1", "0.5"]}, (0, 1), plots=False)
    alone = run_batch(specs, tmp_path / "alone", jobs=1, group=1, aggregate_plots=False)
    grouped = run_batch(specs, tmp_path / "grouped", jobs=1, group=6, aggregate_plots=False)
    status = [r.status for r in grouped.records]
    assert status == ["ok", "ok", "failed", "failed", "failed", "failed"]
    assert status == [r.status for r in alone.records]
    assert "brittle law gave up" in grouped.records[2].reason
    assert_same_runs(specs, tmp_path / "alone", tmp_path / "grouped")
    # The failed runs kept their partial outputs, marked incomplete, as alone.
    failed = json.loads((tmp_path / "grouped" / specs[2].run_id / "summary.json").read_text())
    assert failed["complete"] is False and "brittle law gave up" in failed["error"]


def test_group_must_be_positive(mission: Path, tmp_path: Path) -> None:
    from fctl.errors import ParameterError

    specs = plan_batch([mission], {}, (0,), plots=False)
    with pytest.raises(ParameterError):
        run_batch(specs, tmp_path / "out", group=0, aggregate_plots=False)


def test_grouped_runs_on_ray_are_byte_identical_to_runs_alone(mission: Path, tmp_path: Path) -> None:
    ray = pytest.importorskip("ray", reason="ray is not installed (pip install 'fctl[ray]')")
    specs = plan_batch([mission], {"serial.k": ["0.4", "0.9"]}, (0, 1, 2), dynamics="kinematic", plots=False)
    alone = run_batch(specs, tmp_path / "alone", jobs=2, group=1, aggregate_plots=False)
    on_ray = run_batch(specs, tmp_path / "ray", backend="ray", jobs=2, group=32, aggregate_plots=False)
    assert not ray.is_initialized()
    # Six runs over Ray's two CPUs: two tasks of three runs.
    assert sorted(r.group_size for r in on_ray.records) == [3] * 6
    assert len({r.group for r in on_ray.records}) == 2
    assert [r.status for r in on_ray.records] == [r.status for r in alone.records]
    assert_same_runs(specs, tmp_path / "alone", tmp_path / "ray")
    tick = json.loads((tmp_path / "ray" / specs[0].run_id / "run.json").read_text())["group_tick"]
    assert tick == "stacked"
    assert rows(alone.results_csv) == rows(on_ray.results_csv)


PER_ROBOT = """\
mission per_robot
robot diffdrive
robots 3, 4: profile small
robot 4: limits v_max=0.3
robots 2, 3: serial k=0.8
robot 3: neighbour noise_beta=2deg range=2.5
team column spacing=1.2 origin=(3, 0)
duration 4s
leader v=0.2 omega=0.05
neighbour noise_d=0.01
obstacle enabled=off
serial d0=0.8 k=0.5
"""


@pytest.mark.parametrize(
    "extra",
    ["", "follows 2 -> 1, 3 -> 2, 4 -> 3 beta0=10deg\n", "robot 2: neighbour outage=1s..2s\n"],
    ids=["gains-sensors-profiles", "link-setpoints", "outage"],
)
def test_per_robot_settings_group_exactly_as_alone(tmp_path: Path, extra: str) -> None:
    # Per-robot gains, sensors, limits and profiles (a mixed team), per-link set-points and a
    # per-robot outage: every run of a group is the run alone, whichever tick the group takes.
    mission = tmp_path / "per_robot.mission"
    mission.write_text(PER_ROBOT + extra)
    specs = plan_batch([mission], {"serial.k": ["0.4", "0.9"]}, (0, 1), dynamics="kinematic", plots=False)
    alone = run_batch(specs, tmp_path / "alone", jobs=1, group=1, aggregate_plots=False)
    grouped = run_batch(specs, tmp_path / "grouped", jobs=1, group=4, aggregate_plots=False)
    assert [r.status for r in alone.records] == ["ok"] * 4
    assert [r.status for r in grouped.records] == ["ok"] * 4
    assert_same_runs(specs, tmp_path / "alone", tmp_path / "grouped")
    # Per-robot values and faults step each member's own tick (said in run.json).
    tick = json.loads((tmp_path / "grouped" / specs[0].run_id / "run.json").read_text())["group_tick"]
    assert tick == ("each (sensor faults)" if "outage" in extra else "each (per-robot or per-link values)")
