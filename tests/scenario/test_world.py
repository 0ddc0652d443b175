"""fctl.scenario.world: the shipped worlds, YAML validation, signed distances and outlines."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fctl.errors import ConfigError
from fctl.scenario import world as world_module
from fctl.scenario.world import Box, Cylinder, Polygon, Wall, World, load_world

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
ROBOT_RADIUS = 0.128  # robots/diffdrive.yaml
LINE_ABREAST = {"R1": 0.0, "R2": -0.8, "R3": -1.6, "R4": -2.4}


def _along(
    world: World, y: float, x0: float = 0.0, x1: float = 20.0
) -> tuple[np.ndarray, np.ndarray]:
    xs = np.linspace(x0, x1, 4001)
    return xs, world.signed_distance(np.column_stack([xs, np.full_like(xs, y)]))


# ---- the shipped worlds ----


@pytest.mark.parametrize("name", ["empty", "wall", "passage", "cluttered"])
def test_every_shipped_world_loads_and_round_trips(name: str) -> None:
    world = load_world(WORLDS / f"{name}.yaml")
    assert world.name == name and world.ground
    assert world.source == WORLDS / f"{name}.yaml"
    assert set(world.starts) == set(LINE_ABREAST)
    assert World.from_dict(json.loads(json.dumps(world.to_dict()))) == world


def test_wall_world_only_the_outer_robot_must_avoid() -> None:
    world = load_world(WORLDS / "wall.yaml")
    for name, y in LINE_ABREAST.items():
        assert world.starts[name] == (0.0, y, 0.0)
    for y in (0.0, -0.8, -1.6):
        assert _along(world, y)[1].min() > ROBOT_RADIUS + 0.4
    xs, d = _along(world, -2.4)
    touching = xs[d < ROBOT_RADIUS]
    assert len(touching) and 11.0 < touching[0] < 12.5  # R4 would hit the wall driving straight
    angle = abs(world.walls[0].yaw)
    assert math.radians(2) < angle < math.radians(6)  # approached at a shallow angle


def test_passage_world_a_column_passes_a_line_abreast_does_not() -> None:
    world = load_world(WORLDS / "passage.yaml")
    xs, d_leader = _along(world, 0.0, 0.0, 18.0)
    assert d_leader.min() > ROBOT_RADIUS + 0.3  # the leader's straight line is clear
    for y in (-0.8, -1.6, -2.4):
        xs, d = _along(world, y, 0.0, 18.0)
        blocked = xs[d < 0]
        assert (
            len(blocked)
            and blocked.min() == pytest.approx(7.0, abs=0.01)
            and blocked.max() == pytest.approx(11.0, abs=0.01)
        )
    # the gap at x = 9: free from y = -0.65 to +0.65
    ys = np.linspace(-3.2, 0.6, 3801)
    free = ys[world.signed_distance(np.column_stack([np.full_like(ys, 9.0), ys])) > 0]
    assert free.min() == pytest.approx(-0.65, abs=2e-3) and free.max() == pytest.approx(
        0.6, abs=2e-3
    )
    gap = 0.65 - (-0.65)
    assert 1.2 <= gap <= 1.5 and gap < 2.4 + 2 * ROBOT_RADIUS


def test_cluttered_world_has_every_kind_and_a_clear_route() -> None:
    world = load_world(WORLDS / "cluttered.yaml")
    assert world.walls == () and world.boxes and world.cylinders and world.polygons
    route = np.array([(0, 0), (3, 0), (6, 1.5), (9, -0.5), (12, 0.5)], dtype=float)
    points = np.vstack([np.linspace(a, b, 200) for a, b in zip(route[:-1], route[1:], strict=True)])
    assert world.signed_distance(points).min() > 1.2


# ---- signed distances against analytic values ----


def test_signed_distance_to_a_wall() -> None:
    world = World(name="w", walls=(Wall(start=(0.0, 0.0), end=(4.0, 0.0), thickness=0.2),))
    points = [(2.0, 0.0), (2.0, 0.05), (2.0, 1.0), (-1.0, 0.0), (5.0, 3.1), (0.1, 0.0)]
    expected = [-0.1, -0.05, 0.9, 1.0, math.hypot(1.0, 3.0), -0.1]
    np.testing.assert_allclose(world.signed_distance(points), expected, atol=1e-12)


def test_signed_distance_to_a_turned_box() -> None:
    world = World(name="b", boxes=(Box(center=(10.0, 0.0), size=(2.0, 1.0, 1.0), yaw=math.pi / 2),))
    # turned by 90 degrees the box spans x 9.5..10.5, y -1..1
    points = [(10.0, 0.0), (10.0, 2.0), (10.5, 0.0), (11.5, 0.0), (10.2, 0.9), (11.5, 2.0)]
    expected = [-0.5, 1.0, 0.0, 1.0, -0.1, math.hypot(1.0, 1.0)]
    np.testing.assert_allclose(world.signed_distance(points), expected, atol=1e-12)


def test_signed_distance_to_a_cylinder() -> None:
    world = World(name="c", cylinders=(Cylinder(center=(1.0, 2.0), radius=0.5),))
    points = [(1.0, 2.0), (1.3, 2.0), (1.0, 4.0), (4.0, 6.0)]
    np.testing.assert_allclose(world.signed_distance(points), [-0.5, -0.2, 1.5, 4.5], atol=1e-12)


def test_signed_distance_to_a_concave_polygon() -> None:
    # a U: the notch between its legs is outside
    u = ((0, 0), (1, 0), (1, 1), (2, 1), (2, 0), (3, 0), (3, 2), (0, 2))
    world = World(name="u", polygons=(Polygon(points=tuple((float(x), float(y)) for x, y in u)),))
    points = [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (-1.0, 1.0), (1.5, 0.0), (2.5, 1.9)]
    expected = [-0.5, 0.5, -0.5, 1.0, 0.5, -0.1]
    np.testing.assert_allclose(world.signed_distance(points), expected, atol=1e-12)


def test_signed_distance_takes_the_nearest_obstacle_and_is_inf_without_any() -> None:
    world = World(
        name="two",
        cylinders=(Cylinder(center=(0.0, 0.0), radius=1.0),),
        boxes=(Box(center=(5.0, 0.0), size=(2.0, 2.0, 1.0)),),
    )
    np.testing.assert_allclose(world.signed_distance([(2.5, 0.0), (3.5, 0.0)]), [1.5, 0.5])
    assert np.isinf(World(name="none").signed_distance(np.zeros((3, 2)))).all()
    assert World(name="none").signed_distance(np.zeros((0, 2))).shape == (0,)
    with pytest.raises(ValueError, match=r"\(P, 2\)"):
        world.signed_distance(np.zeros((3, 3)))


@settings(max_examples=60, deadline=None)
@given(
    cx=st.floats(-5, 5),
    cy=st.floats(-5, 5),
    sx=st.floats(0.1, 3),
    sy=st.floats(0.1, 3),
    px=st.floats(-10, 10),
    py=st.floats(-10, 10),
)
def test_signed_distance_matches_the_box_formula(
    cx: float, cy: float, sx: float, sy: float, px: float, py: float
) -> None:
    world = World(name="b", boxes=(Box(center=(cx, cy), size=(sx, sy, 1.0)),))
    qx, qy = abs(px - cx) - sx / 2, abs(py - cy) - sy / 2
    exact = math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0)
    assert world.signed_distance([(px, py)])[0] == pytest.approx(exact, abs=1e-9)


def test_signed_distance_scales_to_thousands_of_obstacles() -> None:
    rng = np.random.default_rng(0)
    data = {
        "name": "many",
        "boxes": [
            {"center": [float(x), float(y)], "size": [0.3, 0.3, 0.5]}
            for x, y in rng.uniform(-50, 50, (5000, 2))
        ],
    }
    world = World.from_dict(data)
    points = rng.uniform(-50, 50, (64, 2))
    d = world.signed_distance(points)
    corners = np.array([b.center for b in world.boxes])
    # never farther than the nearest box's centre, never nearer than its centre minus half a diagonal
    centre_d = np.linalg.norm(points[:, None, :] - corners[None], axis=-1).min(axis=1)
    assert (d <= centre_d + 1e-9).all() and (d >= centre_d - math.hypot(0.15, 0.15) - 1e-9).all()


def test_outlines_are_closed_polygons_and_circles() -> None:
    world = load_world(WORLDS / "cluttered.yaml")
    rings, circles = world.outlines()
    assert len(rings) == len(world.boxes) + len(world.polygons)
    for ring in rings:
        assert ring.shape[1] == 2 and np.array_equal(ring[0], ring[-1])
    assert circles == [(c.center[0], c.center[1], c.radius) for c in world.cylinders]


def test_extent_is_the_bounds_or_covers_everything() -> None:
    world = load_world(WORLDS / "wall.yaml")
    assert world.extent() == world.bounds
    bare = World(
        name="x",
        cylinders=(Cylinder(center=(5.0, 5.0), radius=1.0),),
        starts={"a": (-2.0, 0.0, 0.0)},
    )
    e = bare.extent(margin=0.5)
    assert (e.xmin, e.xmax, e.ymin, e.ymax) == (-2.5, 6.5, -0.5, 6.5)


# ---- validation ----


def _load(tmp_path: Path, text: str) -> World:
    path = tmp_path / "w.yaml"
    path.write_text(text)
    return load_world(path)


WALLS = "walls:\n  - {start: [0, 5], end: [1, 5]}\n  - {start: [0, 6], end: [1, 6]}\n"
ERRORS = [
    # (yaml, key, message fragment, hint)
    ("wals: []\n", "wals", "unknown key", "did you mean walls?"),
    (
        WALLS + "  - {start: [0, 0], end: [1, 0], thicknes: 0.1}\n",
        "walls[2].thicknes",
        "unknown key",
        "did you mean thickness?",
    ),
    (
        WALLS + "  - {start: [0, 0], end: [1, 0], thickness: -0.1}\n",
        "walls[2].thickness",
        "must be positive",
        None,
    ),
    (
        WALLS + "  - {start: [0, 0], end: [1, 0], thickness: .nan}\n",
        "walls[2].thickness",
        "must be finite",
        None,
    ),
    (
        WALLS + "  - {start: [0, 0], end: [1, 0], height: .inf}\n",
        "walls[2].height",
        "must be finite",
        None,
    ),
    (WALLS + "  - {start: [0, 0], end: [0, 0]}\n", "walls[2].end", "same point", None),
    (WALLS + "  - {start: [0, 0, 0], end: [1, 0]}\n", "walls[2].start", "list of 2 numbers", None),
    (WALLS + "  - {start: [0, x], end: [1, 0]}\n", "walls[2].start[1]", "must be a number", None),
    ("walls:\n  - {end: [1, 0]}\n", "walls[0].start", "missing key", None),
    ("walls: {start: [0, 0]}\n", "walls", "must be a list", None),
    ("boxes:\n  - {center: [0, 0], size: [1, 1]}\n", "boxes[0].size", "list of 3 numbers", None),
    (
        "boxes:\n  - {center: [0, 0], size: [1, 0, 1]}\n",
        "boxes[0].size[1]",
        "must be positive",
        None,
    ),
    (
        "boxes:\n  - {center: [0, 0], size: [1, 1, .nan]}\n",
        "boxes[0].size[2]",
        "must be finite",
        None,
    ),
    (
        "boxes:\n  - {center: [0, 0], size: [1, 1, 1], yaw: 90 degrees}\n",
        "boxes[0].yaw",
        "must be an angle",
        None,
    ),
    (
        "boxes:\n  - {center: [0, 0], size: [1, 1, 1], yaw: true}\n",
        "boxes[0].yaw",
        "must be a number",
        None,
    ),
    ("cylinders:\n  - {center: [0, 0]}\n", "cylinders[0].radius", "missing key", None),
    (
        "cylinders:\n  - {center: [0, 0], radius: 0}\n",
        "cylinders[0].radius",
        "must be positive",
        None,
    ),
    (
        "cylinders:\n  - {center: [0, 0], raduis: 1}\n",
        "cylinders[0].raduis",
        "unknown key",
        "did you mean radius?",
    ),
    ("polygons:\n  - {points: [[0, 0], [1, 0]]}\n", "polygons[0].points", "at least 3", None),
    (
        "polygons:\n  - {points: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n",
        "polygons[0].points",
        "must be simple",
        None,
    ),
    (
        "polygons:\n  - {points: [[0, 0], [1, 0], [1, 0], [0, 1]]}\n",
        "polygons[0].points",
        "repeats",
        None,
    ),
    ("polygons:\n  - {points: [[0, 0], [1, 0], [2, 0]]}\n", "polygons[0].points", "no area", None),
    ("bounds: {xmin: 1, xmax: 0, ymin: 0, ymax: 1}\n", "bounds.xmax", "must exceed", None),
    ("bounds: {xmin: 0, xmax: 1, ymin: 0}\n", "bounds.ymax", "missing key", None),
    ("ground: 1\n", "ground", "true or false", None),
    ("name: [a]\n", "name", "non-empty text", None),
    ("starts:\n  R1: [0, 0]\n", "starts.R1", "[x, y, theta]", None),
    ("starts:\n  R1: [0, 0, 90 dgr]\n", "starts.R1[2]", "must be an angle", None),
    (
        "cylinders:\n  - {center: [0, 0], radius: 1}\nstarts:\n  R1: [0.2, 0, 0]\n",
        "starts.R1",
        "inside an obstacle",
        None,
    ),
]
ERROR_IDS = [
    "unknown-top",
    "unknown-nested",
    "negative",
    "nan",
    "inf",
    "zero-length",
    "point-size",
    "point-type",
    "missing-start",
    "not-a-list",
    "size-length",
    "size-zero",
    "size-nan",
    "bad-angle",
    "bool-angle",
    "missing-radius",
    "zero-radius",
    "unknown-cylinder-key",
    "few-points",
    "bowtie",
    "repeated-point",
    "collinear",
    "bounds-order",
    "bounds-missing",
    "ground-type",
    "name-type",
    "start-length",
    "start-angle",
    "start-inside",
]


@pytest.mark.parametrize(("text", "key", "fragment", "hint"), ERRORS, ids=ERROR_IDS)
def test_validation_errors_name_file_and_key_path(
    tmp_path: Path, text: str, key: str, fragment: str, hint: str | None
) -> None:
    with pytest.raises(ConfigError) as caught:
        _load(tmp_path, text)
    error = caught.value
    assert error.path == str(tmp_path / "w.yaml") and error.key == key
    assert fragment in error.message
    if hint is not None:
        assert error.hint == hint
    assert str(error).startswith(f"{tmp_path / 'w.yaml'}: {key}: error:")


def test_invalid_yaml_is_reported_with_line_and_column(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"invalid YAML at line 4, column 3"):
        _load(tmp_path, "name: x\nwalls:\n  - {start: [0, 0], end: [1, 0]\n  - oops\n")


@pytest.mark.parametrize("text", ["", "- a\n- b\n", "just text\n"], ids=["empty", "list", "scalar"])
def test_a_world_must_be_a_mapping(tmp_path: Path, text: str) -> None:
    with pytest.raises(ConfigError, match="must be a mapping"):
        _load(tmp_path, text)


def test_an_alias_bomb_world_is_refused_quickly(tmp_path: Path) -> None:
    lines = [
        "x0: &x0 {center: [0, 0], radius: 1}",
        "x1: &x1 [*x0, *x0, *x0, *x0, *x0, *x0, *x0, *x0, *x0, *x0]",
    ]
    for i in range(2, 10):
        lines.append(f"x{i}: &x{i} [{', '.join([f'*x{i - 1}'] * 10)}]")
    lines.append("cylinders: *x9")
    start = time.perf_counter()
    with pytest.raises(ConfigError, match="nodes"):
        _load(tmp_path, "\n".join(lines) + "\n")
    assert time.perf_counter() - start < 5.0


def test_angles_are_radians_or_degrees_with_a_suffix(tmp_path: Path) -> None:
    world = _load(
        tmp_path,
        "boxes:\n"
        "  - {center: [0, 0], size: [1, 1, 1], yaw: 90 deg}\n"
        "  - {center: [3, 0], size: [1, 1, 1], yaw: -45deg}\n"
        "  - {center: [6, 0], size: [1, 1, 1], yaw: 0.5}\n"
        "  - {center: [9, 0], size: [1, 1, 1], yaw: 1.5 rad}\n"
        "starts:\n  a: [0, 5, 180 deg]\n",
    )
    yaws = [b.yaw for b in world.boxes]
    np.testing.assert_allclose(yaws, [math.pi / 2, -math.pi / 4, 0.5, 1.5])
    assert world.starts["a"][2] == pytest.approx(math.pi)


def test_defaults_and_closed_polygons(tmp_path: Path) -> None:
    world = _load(
        tmp_path,
        "walls:\n  - {start: [0, 0], end: [1, 0]}\n"
        "polygons:\n  - {points: [[5, 0], [6, 0], [6, 1], [5, 0]]}\n"
        "cylinders:\n",
    )
    assert world.name == "w" and world.ground and world.bounds is None
    assert world.walls[0].thickness == 0.1 and world.walls[0].height == 0.5
    assert world.polygons[0].points == ((5.0, 0.0), (6.0, 0.0), (6.0, 1.0))  # closing point dropped
    assert world.cylinders == ()


def test_thousands_of_obstacles_load_and_the_cap_is_clear(monkeypatch: pytest.MonkeyPatch) -> None:
    boxes = [{"center": [float(i), 0.0], "size": [0.5, 0.5, 0.5]} for i in range(5000)]
    start = time.perf_counter()
    assert World.from_dict({"name": "many", "boxes": boxes}).obstacle_count == 5000
    assert time.perf_counter() - start < 5.0
    monkeypatch.setattr(world_module, "MAX_OBSTACLES", 4999)
    with pytest.raises(ConfigError, match="5000 obstacles; the limit is 4999"):
        World.from_dict({"name": "many", "boxes": boxes})


def test_from_dict_requires_a_name_and_validates() -> None:
    with pytest.raises(ConfigError) as caught:
        World.from_dict({"walls": []})
    assert caught.value.key == "name" and caught.value.path == "<world dict>"
    with pytest.raises(ConfigError) as caught:
        World.from_dict({"name": "x", "cylinders": [{"center": [0, 0], "radius": -1}]})
    assert caught.value.key == "cylinders[0].radius"
