"""Reading a run directory into arrays."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from run_dirs import MODES, SWITCH, write_run

from fctl.errors import ConfigError
from fctl.results import load_run, world_geometry


def test_shapes_and_columns(run_dir: Path) -> None:
    run = load_run(run_dir)
    assert run.t.shape == (101,)
    assert list(run.robots) == [1, 2, 3]
    assert run.x.shape == run.mode.shape == run.target.shape == (101, 3)
    assert run.mode_names == tuple(MODES)
    assert list(run.target[0]) == [0, 1, 2]
    assert run.followers() == [1, 2]
    np.testing.assert_allclose(run.x[:, 0], 0.1 * run.t)
    assert run.robot_radius == pytest.approx(0.13)
    assert run.neighbour_fov().range == 2.0
    assert run.obstacle_fan().rays == 9


def test_modes_follow_the_switches(run_dir: Path) -> None:
    run = load_run(run_dir)
    serial = MODES.index("serial")
    for rid, t_switch in SWITCH.items():
        column = run.column_of(rid)
        first = int(np.flatnonzero(run.mode[:, column] == serial)[0])
        assert run.t[first] == pytest.approx(t_switch)
    assert [e["robot"] for e in run.transitions()] == [2, 3]
    assert run.tick_at(4.05) == 40


def test_unknown_mode_names_are_appended(tmp_path: Path) -> None:
    d = write_run(tmp_path / "r")
    (d / "scene.json").write_text('{"modes": ["serial"]}')
    assert load_run(d).mode_names == ("serial", "parallel")


def test_rows_missing_for_a_robot_read_as_nan(tmp_path: Path) -> None:
    d = write_run(tmp_path / "r", ticks=5)
    lines = (d / "trajectory.csv").read_text().splitlines()
    del lines[3]  # tick 0, robot 3
    (d / "trajectory.csv").write_text("\n".join(lines) + "\n")
    run = load_run(d)
    assert np.isnan(run.x[0, 2]) and run.mode[0, 2] == -1
    assert np.isfinite(run.x[1, 2])


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: (d / "trajectory.csv").unlink(), "trajectory.csv is missing"),
        (lambda d: (d / "trajectory.csv").write_text("t,robot,x\n0,1,0\n"), "missing column"),
        (
            lambda d: (d / "trajectory.csv").write_text(
                (d / "trajectory.csv").read_text().replace("0.1,0.0,parallel", "zz,0.0,parallel", 1)
            ),
            "unreadable row",
        ),
        (lambda d: (d / "events.jsonl").write_text("{not json\n"), "events.jsonl: line 1"),
        (lambda d: (d / "scene.json").write_text("[1]"), "expected a JSON object"),
    ],
    ids=["no-trajectory", "no-columns", "bad-number", "bad-event", "scene-not-object"],
)
def test_bad_run_directories_name_the_file(tmp_path: Path, edit, message: str) -> None:
    d = write_run(tmp_path / "r", ticks=3)
    edit(d)
    with pytest.raises(ConfigError) as err:
        load_run(d)
    assert message in str(err.value)


def test_world_geometry_from_scene(world_run_dir: Path) -> None:
    run = load_run(world_run_dir)
    geometry = world_geometry(run.scene)
    assert len(geometry.polygons) == 2  # the wall and the box
    assert geometry.circles == ((0.3, -1.8, 0.2),)
    assert geometry.bounds == (-3.0, -3.0, 3.0, 2.0)
    assert world_geometry({}).polygons == ()


def test_reading_a_run_does_not_import_matplotlib() -> None:
    code = "import sys, fctl.plot, fctl.results, fctl.plot.style; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
