"""Issue 10 item 2: start poses relative to a robot (``team N relative``, ``start N [from M]``)
through ``fctl check``, ``fmt`` and ``run``: the first tick measures what was written."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import parse_mission
from fctl.dsl.format import format_mission

SETTING = "robot ideal\ndynamics kinematic\nduration 1s\nobstacle enabled=off\n"


def _cli(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _first_tick(run: Path) -> dict[int, dict[str, str]]:
    with open(run / "trajectory.csv", newline="") as handle:
        return {int(r["robot"]): r for r in csv.DictReader(handle) if r["t"] == "0.0"}


def test_the_first_tick_measures_the_written_relative_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A V of five: the layout puts every follower at beta=+30deg, two starts mirror one wing,
    # and robot 5 starts from robot 3 (its target) with its own distance and heading.
    path = tmp_path / "v.mission"
    path.write_text(
        SETTING
        + "team 5 relative d=0.8 beta=30deg gamma=5deg origin=(1, 2) heading=200deg\n"
        "follows 2 -> 1, 3 -> 1, 4 -> 2, 5 -> 3\n"
        "start 3 d=0.8 beta=-30deg gamma=-5deg\n"
        "start 5 from 3 d=0.9 beta=-30deg gamma=0.1\n"
        "serial d0=0.8\n"
    )
    code, out = _cli(capsys, "run", path, "--no-plots", "--out", tmp_path / "run")
    assert code == 0, out
    rows = _first_tick(tmp_path / "run")
    assert (float(rows[1]["x"]), float(rows[1]["y"])) == (1.0, 2.0)
    assert float(rows[1]["theta"]) == math.radians(200)
    written = {
        2: (0.8, math.radians(30), math.radians(5)),
        3: (0.8, math.radians(-30), math.radians(-5)),
        4: (0.8, math.radians(30), math.radians(5)),
        5: (0.9, math.radians(-30), 0.1),
    }
    for robot, (d, beta, gamma) in written.items():
        row = rows[robot]
        assert abs(float(row["d"]) - d) < 1e-12, robot
        assert abs(float(row["beta"]) - beta) < 1e-12, robot
        assert abs(float(row["gamma"]) - gamma) < 1e-12, robot


def test_a_start_from_a_robot_other_than_the_target(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Robot 2 (a chain follower of 1) is placed from robot 3, itself placed in world coordinates.
    path = tmp_path / "m.mission"
    path.write_text(
        SETTING + "team at (0, 0), (9, 9), (-2, 1, 90deg)\nstart 2 from 3 d=1 beta=180deg\nserial\n"
    )
    code, out = _cli(capsys, "run", path, "--no-plots", "--out", tmp_path / "run")
    assert code == 0, out
    rows = _first_tick(tmp_path / "run")
    # beta = 180deg: robot 3 lies straight behind robot 2, which heads 90deg as robot 3 does.
    assert float(rows[2]["x"]) == pytest.approx(-2.0, abs=1e-12)
    assert float(rows[2]["y"]) == pytest.approx(2.0, abs=1e-12)
    assert float(rows[2]["theta"]) == pytest.approx(math.pi / 2, abs=1e-12)


@pytest.mark.parametrize(
    "text",
    [
        "team 3 relative d=0.8 beta=30deg gamma=-10deg heading=90deg origin=(1, 2)",
        "start 3 from 1 d=0.8 beta=-30deg gamma=0",
        "start 2 d=50cm beta=0.1",
    ],
    ids=["layout", "start-from", "start-to-target"],
)
def test_relative_starts_round_trip_through_fmt(text: str) -> None:
    mission = parse_mission(text + "\nserial\n", "t.mission")
    formatted = format_mission(mission)
    assert formatted.splitlines()[0] == text
    assert parse_mission(formatted, "t.mission") == mission


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ("team 3 relative spacing=1", "6:17", "a relative layout places each follower at d from its target, not by spacing"),
        ("team 3 line beta=10deg", "6:13", "beta applies to a relative layout, not a line"),
        ("team 3\nstart 4 d=1", "7:1", "robot 4 does not exist: the team has 3 robots"),
        ("team 3\nstart 1 d=1", "7:1", "robot 1 leads and has no target to start from"),
        ("team 3\nstart 2 from 2 d=1", "7:14", "robot 2 cannot start relative to itself"),
        ("team 3\nstart 2 beta=0", "7:1", "a start needs the distance d"),
        ("team 3\nstart 3 frm 1 d=1", "7:9", "unexpected word 'frm'"),
        ("team 3\nstart 2 d=1s", "7:11", "start d is a length (m, cm, mm), not a time"),
        ("team 3\nstart 2 d=1 bet=0", "7:13", "start has no parameter 'bet' (did you mean beta?)"),
        ("team 3\nstart 2 d=1\nstart 2 d=2", "8:1", "robot 2 is given two starts"),
        ("team 3 relative\nstart 1 from 2 d=1", "7:1", "robot 1 is placed relative to a robot placed relative to it"),
        ("team 3 relative d=0.1", "6:8", "robots 1 and 2 overlap at their start"),
    ],
    ids=["spacing", "beta-on-line", "no-such-robot", "leader", "itself", "no-d", "misspelt-from", "unit",
         "unknown-param", "twice", "cycle", "overlap"],
)
def test_bad_relative_starts_get_located_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, where: str, message: str
) -> None:
    path = tmp_path / "bad.mission"
    path.write_text(SETTING + "serial\n" + text + "\n")
    code, out = _cli(capsys, "check", path)
    assert code == 2, out
    assert "Traceback" not in out
    assert f"{path}:{where}: error: {message}" in out
