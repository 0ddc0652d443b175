"""Rates that the control loop would round are reported, not silently changed; sensors sample
at the control rate unless their rate is written (issue 10 item 6)."""

from __future__ import annotations

import csv
from itertools import pairwise
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import compile_text


def test_a_rate_that_does_not_divide_the_control_rate_is_a_warning():
    c = compile_text("neighbour rate=15Hz\nrates log=5Hz\nserial\n")
    rate = [w for w in c.warnings if w.code == "rate"]
    assert len(rate) == 1
    assert "neighbour rate=15 Hz" in rate[0].message and "at 20 Hz" in rate[0].message
    assert rate[0].span.line == 1


def test_rates_that_divide_draw_no_warning():
    c = compile_text("neighbour rate=10Hz\nobstacle rate=5Hz\nrates control=50Hz log=25Hz check=10Hz\nserial\n")
    assert not [w for w in c.warnings if w.code == "rate"]


# ---- issue 10 item 6: sensors sample at the control rate unless their rate is written ------

RAISED = (
    "robot ideal\ndynamics kinematic\nteam 2 column\nduration 1s\nobstacle enabled=off\n"
    "leader v=0.1 omega=0.2\nserial k=0.5\n"
)


def _measured(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> list[float]:
    path = tmp_path / "m.mission"
    path.write_text(text)
    code = main(["run", str(path), "--no-plots", "--out", str(tmp_path / "run")])
    out = capsys.readouterr()
    assert code == 0, out.out + out.err
    with open(tmp_path / "run" / "trajectory.csv", newline="") as handle:
        return [float(r["d_meas"]) for r in csv.DictReader(handle) if r["robot"] == "2"]


def test_an_unwritten_sensor_rate_is_the_control_rate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    d = _measured(tmp_path, capsys, RAISED + "rates control=50Hz log=50Hz check=50Hz\n")
    assert len(d) == 51
    # A fresh measurement every tick: no two consecutive samples are the same.
    assert all(a != b for a, b in pairwise(d))
    c = compile_text("rates control=50Hz log=50Hz check=50Hz\nserial\n")
    assert (c.scenario.neighbour_rate, c.scenario.obstacle_rate) == (50.0, 50.0)
    assert not [w for w in c.warnings if w.code == "rate"]


def test_a_written_sensor_rate_is_kept(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _measured(
        tmp_path, capsys, RAISED + "rates control=40Hz log=40Hz check=40Hz\nneighbour rate=20Hz\n"
    )
    # Sampled every second tick and held in between.
    assert all(d[k] == d[k + 1] for k in range(0, len(d) - 1, 2))
    assert all(d[k] != d[k + 1] for k in range(1, len(d) - 1, 2))


def test_check_states_implied_rates_that_the_control_rate_rounds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.mission"
    path.write_text("team 2 column\nrates control=50Hz\nserial\n")
    code = main(["check", str(path)])
    out = capsys.readouterr().out
    assert code == 0
    warnings = [line for line in out.splitlines() if ": warning: " in line]
    assert warnings == [
        f"{path}:2:7: warning: rates {key} is not written: its default 20 Hz is not the control "
        f"rate (50 Hz) divided by a whole number; it runs every 2 control ticks, at 25 Hz (write "
        f"'rates {key}=...' with a divisor of 50 Hz)"
        for key in ("log", "check")
    ]
