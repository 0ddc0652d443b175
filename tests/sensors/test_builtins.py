"""What every built-in sensor does alike, through whole runs (``SensorSpec`` on a scenario, run
by ``Simulation``): the fields it declares with their shapes, its rate and the hold between
samples, robots without it, and its own random stream (same seed, same readings; fitting a
sensor changes neither another sensor's numbers nor the run)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from sensor_support import Reading, run, scenario

from fctl.registry.sensors import SensorSpec, get_sensor

# A chain of three driving a left turn; every sensor sees something from the first tick on.
POSES = [(0.0, 0.0, 0.0), (-0.8, 0.1, 0.0), (-1.6, -0.1, 0.0)]
NOISY: dict[str, dict[str, float | bool | str]] = {
    "position": {"noise": 0.05, "heading": True, "noise_theta": 0.01},
    "range": {"noise": 0.05},
    "bearing": {"noise": 0.01, "fov": 2 * math.pi, "line_of_sight": False},
    "relpos": {"noise": 0.05},
}
KINDS = sorted(NOISY)


def _spec(kind: str, name: str = "s", **extra: float | bool | str) -> SensorSpec:
    return SensorSpec(name, kind, {**NOISY[kind], **extra})


def _same(a: Reading, b: Reading) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


def _only(readings: list[Reading], name: str) -> list[Reading]:
    return [{k: v for k, v in r.items() if k.startswith(name + ".")} for r in readings]


@pytest.mark.parametrize("kind", KINDS)
def test_the_reading_holds_every_declared_field_in_its_shape(kind: str) -> None:
    spec = _spec(kind)
    reading = run(scenario(POSES, [spec], duration=0.2))[0][-1]
    assert list(reading) == spec.field_names()
    for name, f in get_sensor(kind).fields.items():
        value = reading[f"s.{name}"]
        assert value.shape == ((3,) if f.per == "robot" else (3, 3))
        assert value.dtype == (bool if f.flag else np.float64)
        if f.per == "other":
            assert np.isnan(np.diag(value)).all()  # nobody measures itself
    assert any(np.isfinite(v).any() for v in reading.values() if v.dtype != bool)


@pytest.mark.parametrize("kind", KINDS)
def test_a_5_hz_sensor_under_20_hz_control_changes_every_4th_tick_and_holds_between(kind: str) -> None:
    readings = _only(run(scenario(POSES, [_spec(kind, rate=5.0)]))[0], "s")
    changed = [not _same(readings[k], readings[k - 1]) for k in range(1, len(readings))]
    assert changed == [k % 4 == 0 for k in range(1, len(readings))]


@pytest.mark.parametrize("kind", KINDS)
def test_a_robot_without_the_sensor_reads_nan_and_the_others_read_as_before(kind: str) -> None:
    # (range excepted: the others no longer measure it)
    fitted = run(scenario(POSES, [_spec(kind)], duration=0.5))[0]
    spec = replace(_spec(kind), per_robot=({}, {"fitted": False}, {}))
    partial = run(scenario(POSES, [spec], duration=0.5))[0]
    for full, part in zip(fitted, partial, strict=True):
        for key, value in part.items():
            row = value[1]
            assert (not row.any()) if value.dtype == bool else np.isnan(row).all(), key
            keep = np.arange(3) != 1
            if kind == "range":  # two-way ranging: nobody measures a robot without a radio
                if value.ndim == 2:
                    assert np.isnan(value[:, 1]).all(), key
                    assert np.array_equal(value[np.ix_(keep, keep)], full[key][np.ix_(keep, keep)], equal_nan=True), key
                else:  # the others' counts lose robot 2 where they measured it
                    lost = np.isfinite(full["s.d"][keep, 1]).astype(float)
                    assert np.array_equal(value[keep], full[key][keep] - lost), key
                continue
            assert np.array_equal(value[keep], full[key][keep], equal_nan=True), key


@pytest.mark.parametrize("kind", KINDS)
def test_the_same_seed_gives_the_same_readings_another_seed_others(kind: str) -> None:
    first = run(scenario(POSES, [_spec(kind)], duration=0.5, seed=3))[0]
    again = run(scenario(POSES, [_spec(kind)], duration=0.5, seed=3))[0]
    other = run(scenario(POSES, [_spec(kind)], duration=0.5, seed=4))[0]
    assert all(_same(a, b) for a, b in zip(first, again, strict=True))
    assert not _same(first[-1], other[-1])


@pytest.mark.parametrize("kind", KINDS)
def test_fitting_a_second_sensor_changes_neither_the_first_nor_the_run(kind: str) -> None:
    gps = _spec("position", "gps")
    alone, runs_alone = run(scenario(POSES, [gps]))
    both, runs_both = run(scenario(POSES, [gps, _spec(kind, "extra")]))
    assert all(_same(a, b) for a, b in zip(alone, _only(both, "gps"), strict=True))
    assert np.array_equal(runs_alone.poses, runs_both.poses)
    bare = run(scenario(POSES, []))[1]
    assert np.array_equal(bare.poses, runs_both.poses)


def test_two_instances_of_one_kind_draw_from_streams_of_their_own() -> None:
    readings = run(scenario(POSES, [_spec("range", "a"), _spec("range", "b")], duration=0.1))[0][-1]
    measured = np.isfinite(readings["a.d"])
    assert measured.any() and not np.array_equal(readings["a.d"][measured], readings["b.d"][measured])
