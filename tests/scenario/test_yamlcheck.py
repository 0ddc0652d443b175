"""The one YAML validator of worlds and robot profiles: schemas, key paths, did-you-mean."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from fctl.errors import ConfigError
from fctl.scenario.robot import load_profile
from fctl.scenario.world import load_world
from fctl.scenario.yamlcheck import (
    Key,
    Node,
    angle,
    check_keys,
    number,
    positive,
    read,
    schema_reader,
    vector,
)

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
INNER = {"x": Key(number, required=True), "yaw": Key(angle, default="90 deg")}
OUTER = {
    "size": Key(vector(3, positive), required=True),
    "mount": Key(schema_reader(INNER)),
    "gain": Key(number, default=2),
}


def _error(data: object) -> ConfigError:
    with pytest.raises(ConfigError) as caught:
        read(Node(data, "f.yaml"), OUTER, noun="a thing")
    return caught.value


def test_values_defaults_and_absent_optional_keys() -> None:
    values = read(Node({"size": [1, 2, 3], "mount": {"x": 0.5}}, "f.yaml"), OUTER)
    assert values == {"size": (1.0, 2.0, 3.0), "mount": {"x": 0.5, "yaw": math.pi / 2}, "gain": 2.0}
    assert read(Node({"size": [1, 1, 1]}, "f.yaml"), OUTER)["mount"] is None


@pytest.mark.parametrize(
    ("data", "key", "message", "hint"),
    [
        ({"size": [1, 1, 1], "mont": {}}, "mont", "unknown key 'mont'", "did you mean mount?"),
        ({"size": [1, 1, 1], "mount": {"x": 1, "yw": 0}}, "mount.yw", "unknown key", "did you mean yaw?"),
        ({"gain": 1}, "size", "missing key", None),
        ({"size": [1, 1, 1], "mount": {"yaw": 0}}, "mount.x", "missing key", None),
        ({"size": [1, -1, 1]}, "size[1]", "must be positive, got -1.0", None),
        ({"size": [1, 1]}, "size", "must be a list of 3 numbers", None),
        ({"size": [1, 1, 1], "mount": {"x": True}}, "mount.x", "must be a number, got True", None),
        ({"size": [1, 1, 1], "mount": {"x": 0, "yaw": "9 grad"}}, "mount.yaw", "must be an angle", None),
        ({"size": [1, 1, 1], "gain": 1e10}, "gain", "is out of range", None),
        ({"size": [1, 1, 1], "mount": [0, 1]}, "mount", "must be a mapping with keys x, yaw", None),
        ([1, 2], "", "a thing must be a mapping of keys to values", None),
    ],
    ids=["unknown", "unknown-nested", "missing", "missing-nested", "range-item", "length", "bool",
         "angle", "magnitude", "not-a-mapping", "document"],
)
def test_errors_name_the_key_path(data: object, key: str, message: str, hint: str | None) -> None:
    error = _error(data)
    assert (error.path, error.key) == ("f.yaml", key)
    assert message in error.message
    if hint is not None:
        assert error.hint == hint


def test_worlds_and_profiles_word_the_same_mistake_alike(tmp_path: Path) -> None:
    world = tmp_path / "w.yaml"
    world.write_text("cylinders:\n  - {center: [0, 0], radius: -1}\n", encoding="utf-8")
    profile = yaml.safe_load((ROBOTS / "diffdrive.yaml").read_text(encoding="utf-8"))
    profile["urdf"] = str(ROBOTS / "diffdrive.urdf")
    profile["kinematic_urdf"] = str(ROBOTS / "diffdrive_kinematic.urdf")
    profile["radius"] = -1
    robot = tmp_path / "r.yaml"
    robot.write_text(yaml.safe_dump(profile), encoding="utf-8")
    with pytest.raises(ConfigError) as w:
        load_world(world)
    with pytest.raises(ConfigError) as r:
        load_profile(robot)
    assert (w.value.key, r.value.key) == ("cylinders[0].radius", "radius")
    assert w.value.message == r.value.message == "must be positive, got -1.0"


def test_a_written_null_is_not_given_only_where_the_schema_says_so() -> None:
    schema = {"bounds": Key(number, nullable=True), "mount": Key(schema_reader(INNER))}
    assert read(Node({"bounds": None}, "f.yaml"), schema) == {"bounds": None, "mount": None}
    with pytest.raises(ConfigError) as caught:
        read(Node({"mount": None}, "f.yaml"), schema)
    assert caught.value.key == "mount" and "must be a mapping" in caught.value.message


def test_check_keys_names_the_key_path_and_the_closest_key() -> None:
    with pytest.raises(ConfigError) as caught:
        check_keys({"thicknes": 1}, ("start", "end", "thickness"), path="w.yaml", key="walls[2]")
    error = caught.value
    assert error.key == "walls[2].thicknes" and error.hint == "did you mean thickness?"
    assert str(error).startswith("w.yaml: walls[2].thicknes: error: unknown key")
