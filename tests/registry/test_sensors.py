"""The sensor registry: the built-ins registered, malformed declarations refused with a message
naming what is wrong, names taken or reserved refused, and a mission's ``SensorSpec`` giving
every robot its settings."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from fctl.registry.sensors import (
    COMMON,
    Field,
    SensorSetting,
    SensorSpec,
    get_sensor,
    register_sensor,
    sensor_names,
    unregister_sensor,
)
from fctl.registry.table import RegistryError

MINE = "mine"


def _read(setup: Any, s: Any, sample: Any) -> dict[str, np.ndarray]:
    return {"v": np.zeros(setup.n)}


@pytest.fixture(autouse=True)
def _unregister() -> Iterator[None]:
    yield
    unregister_sensor(MINE)


def test_the_built_in_sensors_are_registered_as_built_ins() -> None:
    assert {"position", "range", "bearing", "relpos"} <= set(sensor_names())
    for kind in ("position", "range", "bearing", "relpos"):
        sensor = get_sensor(kind)
        assert sensor.builtin and sensor.origin == f"fctl.sensors.{kind}"
        assert set(COMMON) <= set(sensor.all_settings()) and sensor.fields


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"name": "2fast"}, "a sensor name must be"),
        ({"name": "has-dash"}, "a sensor name must be"),
        ({"name": ""}, "a sensor name must be"),
        ({"name": "neighbour"}, "not neighbour or obstacle, got 'neighbour'"),
        ({"name": "obstacle"}, "not neighbour or obstacle, got 'obstacle'"),
        ({"name": "range"}, "already taken by the built-in sensor of fctl.sensors.range"),
        ({"fields": {}}, "declares no fields"),
        ({"fields": {"Bad Field": Field()}}, "field name must be"),
        ({"fields": {"v": Field(per="pair")}}, "must be declared with Field"),  # type: ignore[arg-type]
        ({"fields": {"v": "length"}}, "must be declared with Field"),
        ({"settings": {"rate": SensorSetting(1.0)}}, "setting name must be .* not rate, fitted, got 'rate'"),
        ({"settings": {"fitted": SensorSetting(True)}}, "not rate, fitted, got 'fitted'"),
        ({"settings": {"gain": 2.0}}, r"setting 'gain' must be declared with SensorSetting\(\.\.\.\)"),
        ({"settings": {"gain": SensorSetting(1.0, rule="odd")}}, "setting 'gain': rule must be one of any, positive"),
        ({"settings": {"frame": SensorSetting("sky", choices=("body", "world"))}}, "default 'sky' is not one of its choices"),
        ({"settings": {"frame": SensorSetting("body")}}, "default 'body' is not one of its choices"),
        ({"settings": {"gain": SensorSetting(math.nan)}}, "setting 'gain' needs a finite default"),
        ({"settings": {"gain": SensorSetting(math.inf, integer=True)}}, "needs a finite default"),
    ],
    ids=[
        "leading-digit", "dash", "empty", "reserved-neighbour", "reserved-obstacle", "taken",
        "no-fields", "bad-field-name", "bad-per", "bare-field", "common-rate", "common-fitted",
        "bare-setting", "unknown-rule", "choice-default", "choice-without-choices", "nan-default",
        "inf-integer",
    ],
)  # fmt: skip
def test_malformed_declarations_are_refused(kwargs: dict[str, Any], message: str) -> None:
    args: dict[str, Any] = {"name": MINE, "read": _read, "fields": {"v": Field()}, **kwargs}
    with pytest.raises(RegistryError, match=message):
        register_sensor(**args)
    if args["name"] == MINE:
        assert MINE not in sensor_names()


def test_a_user_sensor_registers_and_the_same_file_may_register_it_again() -> None:
    first = register_sensor(MINE, read=_read, fields={"v": Field("length")}, doc="one value")
    assert get_sensor(MINE) is first and not first.builtin and first.origin == __file__
    again = register_sensor(MINE, read=_read, fields={"v": Field("length"), "w": Field()})
    assert get_sensor(MINE) is again and list(again.fields) == ["v", "w"]


def test_an_unknown_sensor_suggests_the_nearest_name() -> None:
    with pytest.raises(RegistryError, match="unknown sensor 'postion'") as err:
        get_sensor("postion")
    assert "position" in (err.value.hint or "")


def test_unregistering_leaves_the_built_ins() -> None:
    unregister_sensor("position")
    assert "position" in sensor_names()


def test_a_setting_is_written_as_its_kind() -> None:
    kinds = [SensorSetting(True).kind, SensorSetting("a", choices=("a",)).kind, SensorSetting(3.0, integer=True).kind, SensorSetting(0.5).kind]
    assert kinds == ["bool", "choice", "integer", "number"]


def test_only_per_robot_fields_with_csv_are_logged() -> None:
    assert Field().logged and not Field(csv=False).logged and not Field(per="other").logged


def test_a_spec_gives_every_robot_the_defaults_the_teams_values_and_its_own() -> None:
    spec = SensorSpec("cam", "bearing", {"noise": 0.01, "line_of_sight": False}, ({}, {"noise": 0.2, "fitted": False}, {}))
    s = spec.values(3)
    assert set(s) == set(get_sensor("bearing").all_settings())
    assert s["noise"].tolist() == [0.01, 0.2, 0.01]
    assert s["fov"].tolist() == [math.radians(120)] * 3 and s["rate"].tolist() == [0.0] * 3
    assert s["fitted"].dtype == bool and s["fitted"].tolist() == [True, False, True]
    assert s["line_of_sight"].tolist() == [False] * 3
    assert spec.field_names() == ["cam.bearing", "cam.count"]
    words = SensorSpec("mc", "relpos", {"frame": "world"}, ({"frame": "body"}, {})).values(2)["frame"]
    assert words.tolist() == ["body", "world"]
