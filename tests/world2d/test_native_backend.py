"""The native 2-D backend (``fctl.world2d.backend``): chosen in the mission or on the command
line, recorded only when chosen, refused for physics, and agreeing with PyBullet's kinematic
runs wherever PyBullet's own ray casts are exact (the full table: bench/native_agreement.py)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from native_support import EPS, ROOT, lockstep

from fctl.cli import main
from fctl.dsl import compile_mission
from fctl.dsl.format import format_mission
from fctl.dsl.parse import parse_mission
from fctl.errors import FctlError
from fctl.sim.backend import PyBulletBackend
from fctl.world2d.backend import Native2DBackend

MISSION = """world empty
team 3 column
dynamics kinematic
simulator native
duration 3s

serial
"""


def _write(tmp_path: Path, text: str, name: str = "m.mission") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _run(path: Path, out: Path, *options: str) -> dict[str, object]:
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--quiet", *options]) == 0
    return json.loads((out / "summary.json").read_text())


def test_the_simulator_is_recorded_only_when_it_is_not_pybullet(tmp_path: Path) -> None:
    native = _run(_write(tmp_path, MISSION), tmp_path / "native")
    plain = _run(_write(tmp_path, MISSION.replace("simulator native\n", ""), "p.mission"), tmp_path / "plain")
    flag = _run(tmp_path / "p.mission", tmp_path / "flag", "--simulator", "native")
    assert native["simulator"] == "native" and native["parameters"]["simulator"] == "native"  # type: ignore[index]
    assert json.loads((tmp_path / "native" / "scene.json").read_text())["simulator"] == "native"
    assert flag["simulator"] == "native"
    assert "simulator" not in plain and "simulator" not in plain["parameters"]  # type: ignore[operator]
    assert "simulator" not in json.loads((tmp_path / "plain" / "scene.json").read_text())
    # An empty world: every ray either misses or hits a robot by line of sight, where only
    # the body matters, so the runs are the same byte for byte.
    for run in ("native", "flag"):
        for f in ("trajectory.csv", "events.jsonl"):
            assert (tmp_path / run / f).read_bytes() == (tmp_path / "plain" / f).read_bytes()


def test_the_statement_formats_back_to_itself(tmp_path: Path) -> None:
    path = _write(tmp_path, MISSION)
    assert format_mission(parse_mission(MISSION, path)) == MISSION
    assert main(["fmt", "--check", str(path)]) == 0


def test_physics_on_the_native_simulator_is_a_located_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, MISSION.replace("dynamics kinematic\n", ""))
    assert main(["check", str(path)]) != 0
    assert f"{path}:3:1: error: simulator native runs kinematic missions only" in capsys.readouterr().err
    plain = _write(tmp_path, MISSION.replace("simulator native\n", ""), "p.mission")
    assert main(["run", str(plain), "--out", str(tmp_path / "o"), "--dynamics", "physics", "--simulator", "native", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "--simulator: native runs kinematic missions only" in err and "Traceback" not in err


def test_the_backend_refuses_physics_and_tilted_rays() -> None:
    mission = ROOT / "missions" / "paper" / "fig5_serial.mission"
    with pytest.raises(FctlError, match="kinematic missions only"):
        Native2DBackend().build(compile_mission(mission).scenario)
    backend = Native2DBackend()
    backend.build(compile_mission(mission, {"dynamics": "kinematic"}).scenario)
    with pytest.raises(FctlError, match="horizontal rays only, but ray 1 runs from z = 0.08 to z = 0.2"):
        backend.cast(np.array([[0.0, 0.0, 0.08], [0.0, 0.0, 0.08]]), np.array([[1.0, 0.0, 0.08], [1.0, 0.0, 0.2]]))


def test_robot_ids_and_hits_are_numbered_as_in_pybullet() -> None:
    sc = compile_mission(ROOT / "missions" / "paper" / "fig6a.mission", {"dynamics": "kinematic"}).scenario
    pb, native = PyBulletBackend(), Native2DBackend()
    try:
        pb.build(sc)
        native.build(sc)
        assert np.array_equal(native.robot_ids, pb.robot_ids) and native.robot_ids[0] == 2  # ground, wall
        # From robot 4 towards the wall (1) and up the row of robots (2..5) to robot 3.
        starts = np.array([[0.0, -2.4, 0.08], [0.05, -2.2, 0.09]])
        ends = np.array([[3.0, -4.0, 0.08], [0.05, 0.5, 0.09]])
        assert native.cast(starts, ends).uid.tolist() == pb.cast(starts, ends).uid.tolist() == [1, 4]
    finally:
        pb.close()
        native.close()


def test_a_run_on_the_native_backend_imports_no_pybullet() -> None:
    code = (
        "import sys; from fctl.engine.simulation import Simulation; "
        f"Simulation.from_mission({str(ROOT / 'missions/theory/thm2_parallel_chain.mission')!r}, "
        "{'simulator': 'native', 'duration': '1'}).run(); print('pybullet' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# Shipped missions whose rays, within their sensors' range, hit only robots by line of sight
# (where only the body counts) or flat faces away from edges (where PyBullet is exact): the
# poses agree to EPS and the transitions exactly, over the full 60 s of bench/native_agreement.py.
AGREE = ["paper/fig5_serial", "theory/thm2_parallel_chain", "theory/prop3_avoid", "examples/mixed_team"]


@pytest.mark.parametrize("name", AGREE)
def test_shipped_missions_agree_where_pybullets_rays_are_exact(name: str) -> None:
    a = lockstep(ROOT / "missions" / f"{name}.mission", duration=4.0)
    assert a.ticks >= 80
    assert a.same_events and a.max_pose_diff <= EPS and a.split_tick is None


def _exact_box_fraction(start: np.ndarray, end: np.ndarray, centre: np.ndarray, half: np.ndarray, yaw: float) -> float:
    """Where the segment start-end enters the rectangle (slab method in the box's frame)."""
    c, s = np.cos(yaw), np.sin(yaw)
    turn = np.array([[c, s], [-s, c]])
    p, d = turn @ (start[:2] - centre), turn @ (end[:2] - start[:2])
    with np.errstate(divide="ignore"):
        lo, hi = (-half - p) / d, (half - p) / d
    return float(np.minimum(lo, hi).max())


def test_where_the_runs_part_pybullets_ray_is_off_and_the_native_one_exact() -> None:
    # fig6a: robot 4's obstacle fan reaches the wall's near end on the first ticks; near its
    # corner PyBullet's convex ray test (collision margins) stops short of the box.
    mission = ROOT / "missions" / "paper" / "fig6a.mission"
    a = lockstep(mission, duration=60.0, ticks=10)
    assert a.cause_tick is not None and a.obstacle_error > EPS and a.worst_ray is not None
    start, end, f_pb, f_native, body = a.worst_ray
    assert body == 1  # the wall
    wall = compile_mission(mission).scenario.world.walls[0]
    centre = 0.5 * (np.array(wall.start) + np.array(wall.end))
    exact = _exact_box_fraction(start, end, centre, 0.5 * np.array([wall.length, wall.thickness]), wall.yaw)
    length = float(np.hypot(*(end[:2] - start[:2])))
    assert abs(f_native - exact) * length < 1e-9
    assert abs(f_pb - exact) * length > EPS
