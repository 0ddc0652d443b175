"""The sensors figure: one panel per logged field of the registered sensors, none without."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import fctl
from fctl.plot.draw import draw_run
from fctl.plot.sensed import plot_sensed
from fctl.registry.sensors import SensorSpec
from fctl.results import load_run

MISSION = Path(__file__).resolve().parents[2] / "missions" / "paper" / "fig5_serial.mission"


def _run(out: Path, sensors: tuple[SensorSpec, ...]) -> Path:
    sc = fctl.compile(MISSION).scenario
    fctl.simulate(dataclasses.replace(sc, dynamics="kinematic", duration=1.0, sensors=sensors), out_dir=out, keep_arrays=False)
    return out


def test_every_logged_field_gets_a_panel_with_its_unit(tmp_path: Path) -> None:
    run = load_run(_run(tmp_path / "gps", (SensorSpec("gps", "position", {"noise": 0.01, "rate": 5.0}),)))
    fig = plot_sensed(run)
    assert fig is not None
    assert [ax.get_ylabel() for ax in fig.axes] == ["gps.x [m]", "gps.y [m]", "gps.theta [rad]", "gps.fresh"]
    # One step line per robot, exactly the logged values (held between the 5 Hz samples).
    lines = fig.axes[0].get_lines()
    assert len(lines) == 4
    np.testing.assert_array_equal(lines[1].get_ydata(), run.sensed["gps.x"][:, 1])
    assert lines[1].get_drawstyle() == "steps-post"
    assert any(t.get_text() == "not measured" for t in fig.axes[2].texts)  # heading=off: all NaN


def test_a_run_without_registered_sensors_draws_no_sensors_figure(tmp_path: Path) -> None:
    out = _run(tmp_path / "plain", ())
    assert plot_sensed(load_run(out)) is None
    written = draw_run(out)
    assert "sensors" not in written and not (out / "sensors.png").exists()


def test_draw_run_writes_the_sensors_figure(tmp_path: Path) -> None:
    out = _run(tmp_path / "gps", (SensorSpec("gps", "position"),))
    written = draw_run(out, formats=("png",))
    assert written["sensors"] == [out / "sensors.png"]
    assert (out / "sensors.png").stat().st_size > 0


