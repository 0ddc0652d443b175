"""Registered sensors as the engine runs them (``fctl.sensing.registered``): a user's sensor that
returns a malformed reading or raises is stopped with a message naming it, its file and the
problem; the rays a sensor asks for come back to it, in its order, beside other sensors' rays."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from sensor_support import read_still, run, scenario

from fctl.registry.sensors import Field, SensorSpec, register_sensor, unregister_sensor
from fctl.scenario.world import Box, World
from fctl.sensing.registered import SensorReadError

USER = "probe"
POSES = [(0.0, 0.0, 0.0), (0.0, 2.0, 0.0)]


@pytest.fixture(autouse=True)
def _unregister() -> Iterator[None]:
    yield
    unregister_sensor(USER)


def _fit(read: Any, rays: Any = None, fields: dict[str, Field] | None = None) -> None:
    register_sensor(USER, read=read, rays=rays, fields=fields or {"v": Field(), "m": Field(per="other")})


def _start(sensors: list[SensorSpec]) -> None:
    run(scenario(POSES, sensors, duration=0.05), still=True)


@pytest.mark.parametrize(
    "reading, problem",
    [
        ({"v": np.zeros(2)}, "returned no field 'm' (it declares v, m)"),
        ({"v": np.zeros(3), "m": np.zeros((2, 2))}, "field 'v' must have shape (2,), got (3,)"),
        ({"v": np.zeros(2), "m": np.zeros(2)}, "field 'm' must have shape (2, 2), got (2,)"),
        ([1.0, 2.0], "must return a mapping of field -> array, got list"),
    ],
    ids=["missing-field", "wrong-shape", "per-other-as-per-robot", "not-a-mapping"],
)
def test_a_malformed_reading_is_refused_naming_the_sensor_and_its_file(reading: Any, problem: str) -> None:
    _fit(lambda setup, s, sample: reading)
    with pytest.raises(SensorReadError) as err:
        _start([SensorSpec("front", USER)])
    message = err.value.message
    assert message.startswith(f"read() of sensor {USER!r} ({__file__}), fitted as 'front': ")
    assert message.endswith(problem)


def test_a_sensor_that_raises_is_named_with_the_time_and_its_traceback() -> None:
    def read(setup: Any, s: Any, sample: Any) -> Any:
        raise ZeroDivisionError("no samples yet")

    _fit(read)
    with pytest.raises(SensorReadError) as err:
        _start([SensorSpec("front", USER)])
    assert err.value.message == f"read() of sensor 'front' ({__file__}) raised at t = 0 s: ZeroDivisionError: no samples yet"
    assert "raise ZeroDivisionError" in err.value.detail


def test_rays_of_the_wrong_shape_are_refused() -> None:
    _fit(lambda setup, s, sample: {"v": np.zeros(2), "m": np.zeros((2, 2))}, rays=lambda setup, s, poses: (np.zeros((2, 2)), np.zeros((2, 2))))
    with pytest.raises(SensorReadError, match=r"rays\(\) of sensor 'probe' .* must return two \(M, 3\) arrays, got \(2, 2\)"):
        _start([SensorSpec("front", USER)])


def test_a_sensors_rays_come_back_in_its_order_after_the_other_sensors_rays() -> None:
    # One ray per robot, 2 m along +x at sensor height: robot 1's meets the box's face at
    # x = 0.85, robot 2's (at y = 2) nothing. A range sensor with line of sight casts its rays
    # before it in the same batch.
    def rays(setup: Any, s: Any, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        starts = np.column_stack([poses[:, :2], np.full(setup.n, 0.1)])
        return starts, starts + [2.0, 0.0, 0.0]

    def read(setup: Any, s: Any, sample: Any) -> dict[str, np.ndarray]:
        return {"fraction": sample.hit_fraction, "hit": sample.hit_body >= 0}

    register_sensor(USER, read=read, rays=rays, fields={"fraction": Field(), "hit": Field(flag=True)})
    world = World(name="boxed", boxes=(Box(center=(1.0, 0.0), size=(0.3, 0.6, 0.5)),))
    got = read_still(POSES, [SensorSpec("uwb", "range", {"line_of_sight": True}), SensorSpec("ahead", USER)], world)
    assert abs(got["ahead.fraction"][0] - 0.85 / 2) < 2e-3 and got["ahead.fraction"][1] == 1.0
    assert got["ahead.hit"].tolist() == [True, False]
    assert abs(got["uwb.d"][0, 1] - 2.0) < 1e-9  # its own rays read back as its own
