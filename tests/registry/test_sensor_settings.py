"""``SensorSetting``'s kinds beyond numbers, switches and words: a time window ``t1..t2``
(default None, no window), a number not given (None), and a field mapping; what a user's
sensor declares, a mission writes and a ``Scenario`` built in code is checked against."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.errors import ParameterError
from fctl.registry.sensors import (
    Field,
    RegistryError,
    SensorSetting,
    SensorSpec,
    check_specs,
    register_sensor,
    unregister_sensor,
)

MINE = "test_windowed"
WINDOW = SensorSetting(None, "time", "nonnegative", interval=True, doc="when it is blind")


def _read(setup, s, sample):  # type: ignore[no-untyped-def]
    return {"v": np.zeros(setup.n)}


@pytest.fixture
def windowed() -> object:
    register_sensor(MINE, read=_read, fields={"v": Field()}, settings={"blind": WINDOW, "gain": SensorSetting(None)})
    yield
    unregister_sensor(MINE)


def test_an_interval_is_its_own_kind_and_other_kinds_stay_as_they_were() -> None:
    assert WINDOW.kind == "interval"
    assert [SensorSetting(True).kind, SensorSetting("a", choices=("a",)).kind, SensorSetting(2, integer=True).kind, SensorSetting(None).kind] == [
        "bool", "choice", "integer", "number",
    ]  # fmt: skip


@pytest.mark.parametrize(
    "setting",
    [
        SensorSetting((3.0, 1.0), "time", "nonnegative", interval=True),
        SensorSetting((-1.0, 1.0), "time", "nonnegative", interval=True),
        SensorSetting(2.0, "time", interval=True),
    ],
    ids=["ends-before-it-starts", "outside-its-rule", "not-a-window"],
)
def test_a_bad_interval_default_is_refused(setting: SensorSetting) -> None:
    with pytest.raises(RegistryError, match="an interval's default is None or a window"):
        register_sensor(MINE, read=_read, fields={"v": Field()}, settings={"blind": setting})


@pytest.mark.usefixtures("windowed")
def test_values_are_n_by_2_windows_nan_for_none() -> None:
    spec = SensorSpec("w", MINE, {"blind": (1.0, 2.0)}, ({}, {"blind": None}, {"blind": (0.0, 0.5)}))
    got = spec.values(3)
    np.testing.assert_array_equal(got["blind"], [[1.0, 2.0], [np.nan, np.nan], [0.0, 0.5]])
    assert got["gain"].shape == (3,) and np.isnan(got["gain"]).all()  # a number not given


@pytest.mark.usefixtures("windowed")
@pytest.mark.parametrize("window", [(2.0, 1.0), (-1.0, 1.0), (1.0, math.inf), 3.0], ids=["reversed", "negative", "infinite", "a-number"])
def test_a_scenario_built_in_code_with_a_bad_window_is_refused_by_name(window: object) -> None:
    with pytest.raises(ParameterError, match="w.blind") as err:
        check_specs([SensorSpec("w", MINE, {"blind": window})], 2, 100.0)  # type: ignore[dict-item]
    assert "a window (t1, t2)" in str(err.value)


@pytest.mark.usefixtures("windowed")
def test_a_good_window_passes() -> None:
    check_specs([SensorSpec("w", MINE, {"blind": (1.0, 2.0)}, ({}, {"blind": None}))], 2, 100.0)


def test_a_mission_writes_a_window_as_t1_dot_dot_t2(tmp_path: Path) -> None:
    # The obstacle instance's faults are intervals: written, per robot too, and blinding the fan.
    path = tmp_path / "w.mission"
    path.write_text(
        "world long_wall\nrobot ideal\nintegration kinematic\nduration 1s\n"
        "team at (25, 5, 0deg), (0, 0.6, -90deg), (3, 0.6, -90deg)\nleader v=0 omega=0\n"
        "sensor front = obstacle range=1m outage=0.5s..2s\nrobot 3: front outage=0s..2s\ndrive v=0 omega=0\n",
        encoding="utf-8",
    )
    out = tmp_path / "run"
    assert main(["run", str(path), "--no-plots", "--quiet", "--out", str(out)]) == 0
    rows = [line.split(",") for line in (out / "trajectory.csv").read_text().splitlines()]
    col = rows[0].index("front.hits")
    hits = {(float(r[0]), r[1]): float(r[col]) for r in rows[1:]}
    assert hits[(0.0, "2")] > 0 and hits[(0.0, "3")] == 0  # robot 3 blind from the start
    assert hits[(0.5, "2")] == 0  # robot 2 from 0.5 s on
