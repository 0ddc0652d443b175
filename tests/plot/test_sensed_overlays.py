"""The sensed log (synthetic casts) and overlays that never draw a ray through a wall."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection

from fctl.errors import ParameterError
from fctl.plot import load_run, plot_footprint
from fctl.plot.occlusion import cast, segment_crosses, visible_wedge
from fctl.results import WorldGeometry, world_geometry
from fctl.results.sensed_log import FILE_NAME, SensedLog, read_sensed

WALL = WorldGeometry(
    polygons=(np.array([[1.0, -2.0], [1.2, -2.0], [1.2, 2.0], [1.0, 2.0], [1.0, -2.0]]),),
    circles=((0.0, 3.0, 0.5),),
    bounds=None,
)


def test_round_trip_of_two_casts(tmp_path: Path) -> None:
    log = SensedLog(tmp_path, robot_ids=[1, 2])
    starts = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, 0.1], [5.0, 0.0, 0.1], [5.0, 0.0, 0.1]])
    ends = starts + [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    log.add(0.0, starts, ends, [0.25, 1.0, 0.5, 0.125], [(2, 1, 1)])
    log.add(0.1, starts[:2], ends[:2], [0.75, 0.0], [], ray_robot=[2, 2])
    assert log.close() == tmp_path / FILE_NAME
    sensed = read_sensed(tmp_path)
    assert sensed is not None
    assert sensed.t.tolist() == [0.0, 0.1]
    s, hits = sensed.rays(0, robot=2)
    np.testing.assert_allclose(hits, [[5.5, 0.0], [5.0, 0.125]], atol=1e-4)
    s, hits = sensed.rays(1)
    np.testing.assert_allclose(hits, [[0.75, 0.0], [0.0, 0.0]], atol=1e-4)
    assert sensed.line_of_sight(0).tolist() == [[2, 1, 1]]
    assert sensed.line_of_sight(1).shape == (0, 3)
    assert sensed.cast_at(0.05) == 0 and sensed.cast_at(-1.0) is None
    assert read_sensed(tmp_path / "nothing-here") is None


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0.0, [[0, 0]], [[1, 0], [2, 0]], [0.5]), "do not match"),
        ((0.0, [[0, 0]] * 3, [[1, 0]] * 3, [0.5] * 3), "split evenly"),
    ],
    ids=["shapes", "uneven"],
)
def test_bad_casts_are_refused(tmp_path: Path, args, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        SensedLog(tmp_path, robot_ids=[1, 2]).add(*args)


def test_time_must_not_go_back_and_close_ends_it(tmp_path: Path) -> None:
    log = SensedLog(tmp_path, robot_ids=[1])
    log.add(1.0, [[0, 0]], [[1, 0]], [1.0])
    with pytest.raises(ParameterError, match="time went back"):
        log.add(0.5, [[0, 0]], [[1, 0]], [1.0])
    log.close()
    with pytest.raises(ParameterError, match="after close"):
        log.add(2.0, [[0, 0]], [[1, 0]], [1.0])


def test_cast_against_analytic_distances() -> None:
    d = cast([[0.0, 0.0]] * 4, [0.0, math.pi / 2, math.pi, math.atan2(1.0, 1.0)], 5.0, WALL)
    # Right: the wall's face at x = 1. Up: the circle's bottom at y = 2.5. Left: nothing.
    # Diagonal: x = 1 at distance sqrt(2).
    np.testing.assert_allclose(d, [1.0, 2.5, 5.0, math.sqrt(2.0)])
    ring = visible_wedge((0.0, 0.0), 0.0, math.radians(60.0), 3.0, WALL, rays=7)
    np.testing.assert_allclose(ring[1:, 0], 1.0)  # every ray of the fan stops at the wall


def test_no_footprint_ray_crosses_a_wall(world_run_dir: Path) -> None:
    run = load_run(world_run_dir)
    geometry = world_geometry(run.scene)
    for time in (0.0, 2.5, 7.5):
        fig = plot_footprint(run, [time])
        segments = [
            seg
            for c in fig.axes[0].collections
            if isinstance(c, LineCollection)
            for seg in c.get_segments()
            if len(seg) == 2
        ]
        assert segments
        crossing = [s for s in segments if segment_crosses(geometry, s[0], s[1], margin=1e-6)]
        assert crossing == [], f"rays through a wall at t = {time}: {crossing[:3]}"


def test_the_check_finds_a_ray_through_a_wall() -> None:
    assert segment_crosses(WALL, (0.0, 0.0), (2.0, 0.0))
    assert not segment_crosses(WALL, (0.0, 0.0), (1.0, 0.0))


def test_render_rays_end_at_walls(world_run_dir: Path) -> None:
    from fctl.render.overlay import ray_segments

    run = load_run(world_run_dir)
    geometry = world_geometry(run.scene)
    hit_something = 0
    for tick in range(0, run.t.size, 10):
        for starts, hits, missed in ray_segments(run, tick, None, None, geometry):
            for a, b in zip(starts, hits, strict=True):
                assert not segment_crosses(geometry, a, b)
            hit_something += int((~missed).sum())
    assert hit_something > 0  # the check ran on rays that did reach an obstacle
