"""A big team's figures: a few legend rows, bands, one mode image, bounded paths, the mission's
name as the title; a team of up to LEGEND_ROBOTS keeps one curve and legend row per robot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.image import AxesImage
from PIL import Image
from run_dirs import write_swarm_run

from fctl.plot import draw_run, load_run, plot_errors, plot_modes, plot_trajectory
from fctl.plot import swarm as swarm_module
from fctl.plot.style import LEGEND_ROBOTS

# A legend this long still fits beside the axes: groups, modes, switch, poses.
MAX_LEGEND_ROWS = 8


@pytest.fixture(scope="module")
def swarm(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # Named like a batch's run folder: the title must come from the mission, not from it.
    return write_swarm_run(tmp_path_factory.mktemp("batch") / "seed=0", robots=200, ticks=21)


def legend_rows(fig) -> list[str]:
    return [t.get_text() for t in fig.legends[0].get_texts()]


def test_a_200_robot_trajectory_has_a_few_legend_rows_and_the_missions_name(swarm: Path) -> None:
    fig = plot_trajectory(load_run(swarm))
    rows = legend_rows(fig)
    assert len(rows) <= MAX_LEGEND_ROWS
    assert rows[:2] == ["1 leader", "199 followers (path in mode colour)"]
    assert {"mode parallel", "mode serial", "mode switch"} <= set(rows)
    assert fig.axes[0].get_title() == "swarm (200 robots)"
    # Two collections of paths (followers, leaders), not a line per robot.
    paths = [c for c in fig.axes[0].collections if isinstance(c, LineCollection)]
    assert len(paths) == 2
    assert sum(len(seg) for c in paths for seg in c.get_segments()) <= 200 * 21 + 200


def test_a_long_swarm_run_keeps_its_paths_within_the_point_budget(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The budget shrunk to fit a small run: 100 robots x 200 ticks is 20,000 logged poses.
    monkeypatch.setattr(swarm_module, "MAX_PATH_POINTS", 2_000)
    run = load_run(write_swarm_run(tmp_path / "long", robots=100, ticks=200, dt=0.05))
    fig = plot_trajectory(run)
    vertices = sum(
        len(seg) for c in fig.axes[0].collections if isinstance(c, LineCollection) for seg in c.get_segments()
    )
    # Each stretch of a mode ends where the next begins: one extra vertex per switch.
    assert 1_000 < vertices <= 2_000 + 100


def test_swarm_errors_are_bands_not_a_line_per_follower(swarm: Path) -> None:
    run = load_run(swarm)
    fig = plot_errors(run)
    rows = legend_rows(fig)
    assert rows == ["median of 199 followers", "25\u201375 %", "5\u201395 %", "min\u2013max", "mode switch"]
    d_panel = fig.axes[0]
    (median,) = [line for line in d_panel.get_lines() if len(line.get_xdata()) == run.t.size]
    errors = run.d[:, run.followers()] - run.d0[:, run.followers()]
    np.testing.assert_allclose(median.get_ydata(), np.median(errors, axis=1))
    assert fig.axes[0].get_title() == "swarm: formation errors"


def test_swarm_modes_are_one_image_with_a_few_robot_ticks(swarm: Path) -> None:
    run = load_run(swarm)
    fig = plot_modes(run)
    (ax,) = fig.axes
    (image,) = ax.get_images()
    assert isinstance(image, AxesImage)
    assert image.get_array().shape == (200, run.t.size)
    # R150 switches at 2.5 s: serial (code 1) from the tick at 2.5 s on, parallel before.
    row = np.asarray(image.get_array())[149]
    assert row[4] == 0 and row[5] == 1
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert 2 <= len(labels) <= 10 and labels[0] == "R1"
    assert len(legend_rows(fig)) == 2


def test_draw_run_writes_readable_swarm_figures(swarm: Path, tmp_path: Path) -> None:
    written = draw_run(swarm, tmp_path / "out", dpi=60)
    for paths in written.values():
        with Image.open(paths[0]) as im:
            assert im.size == (384, 288)


def test_a_team_of_legend_robots_keeps_a_row_per_robot(tmp_path: Path) -> None:
    run = load_run(write_swarm_run(tmp_path / "seed=1", robots=LEGEND_ROBOTS, ticks=5))
    fig = plot_trajectory(run)
    rows = legend_rows(fig)
    assert rows[:3] == ["R1 (leader)", "R2", "R3"]
    assert sum(r.startswith("R") for r in rows) == LEGEND_ROBOTS
    assert fig.axes[0].get_title() == "swarm"
    errors = plot_errors(run)
    assert sum(r.startswith("R") for r in legend_rows(errors)) == LEGEND_ROBOTS - 1
    assert not plot_modes(run).axes[0].get_images()


def test_the_title_falls_back_to_the_scenes_name(tmp_path: Path) -> None:
    run_dir = write_swarm_run(tmp_path / "default", robots=3, ticks=3)
    (run_dir / "summary.json").write_text('{"complete": true}')
    assert plot_trajectory(load_run(run_dir)).axes[0].get_title() == "swarm"


def test_a_swarms_sensor_readings_are_bands(tmp_path: Path) -> None:
    from fctl.plot.sensed import plot_sensed

    run_dir = write_swarm_run(tmp_path / "seed=2", robots=50, ticks=11)
    # A registered sensor's field (gps.x) logged beside the standard columns: here the x itself.
    lines = (run_dir / "trajectory.csv").read_text().splitlines()
    rows = [lines[0] + ",gps.x"] + [line + "," + line.split(",")[3] for line in lines[1:]]
    (run_dir / "trajectory.csv").write_text("\n".join(rows) + "\n")
    fig = plot_sensed(load_run(run_dir))
    assert fig is not None
    assert legend_rows(fig) == ["median of 50 robots", "25\u201375 %", "5\u201395 %", "min\u2013max"]
