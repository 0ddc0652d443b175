"""The run figures: files of the requested size and format, and what the Figures hold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.colors import to_hex
from matplotlib.patches import Polygon
from PIL import Image
from run_dirs import MODES, SWITCH, pixel_size

from fctl.cli.figures import cli_plot
from fctl.errors import ParameterError
from fctl.plot import (
    animate_run,
    draw_run,
    load_run,
    plot_errors,
    plot_footprint,
    plot_modes,
    plot_trajectory,
)
from fctl.plot.style import mode_colours, robot_colour


@pytest.mark.parametrize(
    ("size", "dpi"), [((6.4, 4.8), 100), ((3.5, 2.6), 200)], ids=["default", "column"]
)
def test_draw_run_writes_pngs_of_the_requested_size(
    run_dir: Path, tmp_path: Path, size, dpi
) -> None:
    written = draw_run(run_dir, tmp_path / "out", size=size, dpi=dpi)
    assert set(written) == {"trajectory", "errors", "modes"}
    for name, paths in written.items():
        assert paths == [tmp_path / "out" / f"{name}.png"]
        with Image.open(paths[0]) as im:
            assert im.format == "PNG"
            assert im.size == pixel_size(size, dpi)


def test_svg_and_pdf_when_asked(world_run_dir: Path) -> None:
    written = draw_run(
        world_run_dir, formats=("png", "SVG", ".pdf"), dpi=60, footprint_times=(2.5,)
    )
    assert set(written) == {"trajectory", "errors", "modes", "footprint"}
    for paths in written.values():
        assert [p.suffix for p in paths] == [".png", ".svg", ".pdf"]
        assert all(p.parent == world_run_dir for p in paths)
        assert "<svg" in paths[1].read_text()[:500]
        assert paths[2].read_bytes()[:5] == b"%PDF-"


def test_unknown_format_is_refused(run_dir: Path) -> None:
    with pytest.raises(ParameterError, match="unsupported jpg"):
        draw_run(run_dir, formats=("jpg",))


def test_trajectory_figure(world_run_dir: Path) -> None:
    run = load_run(world_run_dir)
    fig = plot_trajectory(run, pose_every=5.0)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert ax.get_aspect() == 1.0
    # Robot paths in their colours.
    paths = {
        line.get_label(): to_hex(line.get_color())
        for line in ax.get_lines()
        if line.get_label().startswith("R")
    }
    assert paths == {"R1 (leader)": robot_colour(1), "R2": robot_colour(2), "R3": robot_colour(3)}
    # Mode bands: R1 one piece (parallel), R2 and R3 two pieces each (parallel then serial).
    colours = mode_colours(MODES)
    bands = [c for c in ax.collections if isinstance(c, LineCollection)]
    band_colours = [[to_hex(c) for c in b.get_colors()] for b in bands]
    assert band_colours == [
        [colours["parallel"]],
        [colours["parallel"], colours["serial"]],
        [colours["parallel"], colours["serial"]],
    ]
    # Obstacles filled; robots at 0, 5, 10 s drawn as triangles of the robot's true size.
    assert any(isinstance(c, PatchCollection) for c in ax.collections)
    triangles = [
        c
        for c in ax.collections
        if type(c).__name__ == "PolyCollection" and len(c.get_paths()[0].vertices) <= 4
    ]
    assert len(triangles) == 3
    nose = triangles[0].get_paths()[0].vertices[0]
    assert nose == pytest.approx([0.13, 0.0])  # R1 at (0, 0) heading +x, radius 0.13
    # Switch markers at the switching robots' positions.
    markers = [line for line in ax.get_lines() if line.get_marker() == "D"]
    assert len(markers) == len(SWITCH)
    x_switch = float(markers[0].get_xdata()[0])
    assert x_switch == pytest.approx(0.1 * 4.0 - 0.6 - 0.2 * np.exp(-4.0), abs=1e-6)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"mode parallel", "mode serial", "mode switch", "obstacle"} <= set(labels)


def test_errors_figure(run_dir: Path) -> None:
    run = load_run(run_dir)
    fig = plot_errors(run)
    assert [ax.get_ylabel() for ax in fig.axes] == [
        r"$d - d_0$ [m]",
        r"$\beta - \beta_0$ [rad]",
        r"$\gamma$ [rad]",
    ]
    assert fig.axes[-1].get_xlabel() == "time [s]"
    d_panel = fig.axes[0]
    lines = [line for line in d_panel.get_lines() if line.get_label().startswith("R")]
    assert [line.get_label() for line in lines] == ["R2 \u2192 R1", "R3 \u2192 R2"]
    assert to_hex(lines[1].get_color()) == robot_colour(3)
    np.testing.assert_allclose(lines[0].get_ydata(), run.d[:, 1] - run.d0[:, 1])
    beta_err = [line for line in fig.axes[1].get_lines() if line.get_label().startswith("R")][
        0
    ].get_ydata()
    assert np.all(np.abs(beta_err) <= np.pi)
    for ax in fig.axes:
        (switches,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        xs = sorted(seg[0][0] for seg in switches.get_segments())
        assert xs == sorted(SWITCH.values())


def test_modes_figure(run_dir: Path) -> None:
    run = load_run(run_dir)
    fig = plot_modes(run)
    (ax,) = fig.axes
    colours = mode_colours(MODES)
    spans = ax.collections
    assert len(spans) == 3
    r2 = spans[1]
    assert [to_hex(c) for c in r2.get_facecolors()] == [colours["parallel"], colours["serial"]]
    starts = sorted(path.vertices[:, 0].min() for path in r2.get_paths())
    assert starts == pytest.approx([0.0, SWITCH[2]])
    assert [t.get_text() for t in ax.get_yticklabels()] == ["R1", "R2", "R3"]


def test_footprint_figure(run_dir: Path) -> None:
    run = load_run(run_dir)
    fig = plot_footprint(run, [1.0, 2.5])
    assert len(fig.axes) == 2
    assert fig.axes[1].get_title() == "t = 2.5 s"
    # The neighbour wedges, as polygons (cut by occluders; this world has none): apex, then
    # an arc of the sensor's range spanning its 120 degree field of view.
    wedges = [p.get_xy() for p in fig.axes[0].patches if isinstance(p, Polygon)]
    assert len(wedges) == 2
    apex, arc = wedges[0][0], wedges[0][1:-1]
    np.testing.assert_allclose(np.hypot(*(arc - apex).T), 2.0)
    span = np.degrees(np.ptp(np.unwrap(np.arctan2(*(arc - apex).T[::-1]))))
    assert span == pytest.approx(120.0)
    # R3 is lost between 2 and 3 s: its sight line is dashed only in the second panel.
    dashed = [line for line in fig.axes[1].get_lines() if line.get_linestyle() == "--"]
    assert len(dashed) == 1
    assert not [line for line in fig.axes[0].get_lines() if line.get_linestyle() == "--"]
    with pytest.raises(ParameterError, match="outside the run"):
        plot_footprint(run, [42.0])


def test_footprint_draws_logged_ray_hits(run_dir: Path) -> None:
    from fctl.results.sensed_log import SensedLog, read_sensed

    # R2's three rays at t = 1: two hit (at 40 % and 70 %), one saw nothing.
    log = SensedLog(run_dir, robot_ids=[1, 2, 3])
    starts = np.array([[0.0, -0.5], [0.0, -0.5], [0.0, -0.5]])
    ends = np.array([[1.0, -0.5], [0.0, 0.5], [-1.0, -0.5]])
    log.add(1.0, starts, ends, [0.4, 0.7, 1.0], [(2, 1, 1), (3, 2, 0)], ray_robot=[2, 2, 2])
    log.close()
    written = draw_run(run_dir, dpi=50, footprint_times=(1.0,))
    assert written["footprint"][0].is_file()
    fig = plot_footprint(load_run(run_dir), [1.0], sensed=read_sensed(run_dir))
    ax = fig.axes[0]
    hits = [line for line in ax.get_lines() if line.get_marker() == "x" and len(line.get_xdata())]
    assert len(hits) == 1
    np.testing.assert_allclose(hits[0].get_xydata(), [[0.4, -0.5], [0.0, 0.2]], atol=1e-4)
    rays = [c for c in ax.collections if isinstance(c, LineCollection) and len(c.get_segments()) == 3]
    ends_drawn = np.array([seg[1] for seg in rays[0].get_segments()])
    np.testing.assert_allclose(ends_drawn, [[0.4, -0.5], [0.0, 0.2], [-1.0, -0.5]], atol=1e-4)
    # The logged line of sight R3 -> R2 was blocked: dashed, though trajectory.csv says seen.
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert len(dashed) == 1


def test_animation(run_dir: Path, tmp_path: Path) -> None:
    path = animate_run(run_dir, tmp_path / "a.gif", fps=5, stride=25, size=(3.0, 2.0), dpi=60)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.size == (180, 120)
        assert im.n_frames == 5  # ticks 0, 25, 50, 75, 100
        assert im.info["duration"] == 200


def test_cli_plot(run_dir: Path, tmp_path: Path, capsys) -> None:
    assert cli_plot(run_dir, ("png",), tmp_path / "o", footprint_times=(1.0,), gif=True) == 0
    out = capsys.readouterr().out.split()
    names = sorted(Path(p).name for p in out)
    assert names == ["errors.png", "footprint.png", "modes.png", "trajectory.gif", "trajectory.png"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("missing",), "no such run directory"),
        ((None, ("bmp",)), "unsupported bmp"),
        ((None, ("png",), None, (99.0,)), "outside the run"),
    ],
    ids=["no-dir", "bad-format", "bad-time"],
)
def test_cli_plot_bad_input(run_dir: Path, tmp_path: Path, capsys, args, message: str) -> None:
    first = tmp_path / args[0] if args[0] else run_dir
    assert cli_plot(first, *args[1:]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
