"""A second ray fan, ``sensor front = obstacle ...``: an instance of the paper's obstacle sensor
that guards, laws and trajectory.csv read under its fields, while the team's own fan (the
``obstacle`` section) feeds the paper's laws exactly as without it."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.scenario import named_profile

pytestmark = pytest.mark.usefixtures("forget_user_code")

# worlds/long_wall.yaml: a wall along the x axis, faces at y = +-0.05. Robot 2 faces it from
# 0.6 m, robot 3 has it behind (the fan looks ahead only), robot 1 is the parked leader.
STILL = """\
world long_wall
robot ideal
integration {mode}
duration 1s
team at (25, 5, 0deg), (0, 0.6, -90deg), (3, 0.6, 90deg)
leader v=0 omega=0
neighbour range=30 fov=360deg
obstacle rays=72 fov=355deg range=3
sensor front = obstacle fov=60deg rays=9 range=1m
{extra}
drive v=0 omega=0
"""

# Robot 2 drives at the wall until its second fan reads it nearer than 0.4 m.
APPROACH = """\
world long_wall
robot ideal
integration {mode}
duration 12s
team at (25, 5, 0deg), (0, 1.4, -90deg)
leader v=0 omega=0
neighbour range=30 fov=360deg
sensor front = obstacle fov=60deg rays=9 range=1m
mode go: drive v=0.1 omega=0
mode halt: drive v=0 omega=0 final
go -> halt when reading front.nearest < 0.4m
"""

CONTRACT = 18  # trajectory.csv's columns up to `obstacle`, before any registered sensor's


def _run(tmp_path: Path, text: str, name: str, *extra: str) -> Path:
    path = tmp_path / f"{name}.mission"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / name
    assert main(["run", str(path), "--no-plots", "--quiet", "--out", str(out), *extra]) == 0
    return out


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "trajectory.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def _first(rows: list[dict[str, str]], robot: int) -> dict[str, str]:
    return next(r for r in rows if r["robot"] == str(robot))


@pytest.mark.parametrize("mode", ["kinematic", "physics"])
def test_the_second_fan_sees_the_wall_only_where_it_points(tmp_path: Path, mode: str) -> None:
    rows = _rows(_run(tmp_path, STILL.format(mode=mode, extra=""), "still"))
    mount = float(named_profile("ideal").obstacle_mount.x)
    facing, away = _first(rows, 2), _first(rows, 3)
    # The team's all-round fan sees the wall from both robots ...
    assert float(facing["obstacle"]) < 3.0 and float(away["obstacle"]) < 3.0
    # ... the forward fan from robot 2 only: the face 0.55 m ahead of the centre, seen from the
    # mount, square on (eq. (11)'s alpha = pi/2, the unstable heading of Proposition 3).
    assert float(facing["front.nearest"]) == pytest.approx(0.55 - mount, abs=2e-3)
    assert float(facing["front.alpha"]) == pytest.approx(math.pi / 2, abs=1e-3)
    assert float(facing["front.hits"]) == 9.0
    assert math.isnan(float(away["front.nearest"])) and math.isnan(float(away["front.alpha"]))
    assert float(away["front.hits"]) == 0.0


def test_a_robot_may_have_a_fan_of_its_own(tmp_path: Path) -> None:
    text = STILL.format(mode="kinematic", extra="robot 2: front rays=1 range=0.4m")
    rows = _rows(_run(tmp_path, text, "own"))
    # One ray of 0.4 m from robot 2's mount falls short of the face; robot 3 keeps the team's.
    assert float(_first(rows, 2)["front.hits"]) == 0.0
    text = STILL.format(mode="kinematic", extra="robot 2: front rays=1")
    assert float(_first(_rows(_run(tmp_path, text, "one")), 2)["front.hits"]) == 1.0


@pytest.mark.parametrize("mode", ["kinematic", "physics"])
def test_the_main_fan_and_the_run_are_the_same_with_or_without_a_second_fan(tmp_path: Path, mode: str) -> None:
    mission = (Path(__file__).parents[2] / "missions/theory/prop3_avoid.mission").read_text(encoding="utf-8")
    short = mission.replace("duration 50s", "duration 6s")
    extra = short.replace("obstacle rays=72 fov=355deg range=3", "obstacle rays=72 fov=355deg range=3\nsensor front = obstacle fov=90deg rays=9 range=1m noise=0.01")
    assert extra != short
    plain, fitted = _run(tmp_path, short, "plain"), _run(tmp_path, extra, "fitted")
    cut = lambda out: [line.split(",")[:CONTRACT] for line in (out / "trajectory.csv").read_text().splitlines()]  # noqa: E731
    assert cut(plain) == cut(fitted)
    assert (plain / "events.jsonl").read_bytes() == (fitted / "events.jsonl").read_bytes()
    header = (fitted / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[CONTRACT - 1] == "obstacle" and header[CONTRACT:] == ["front.nearest", "front.alpha", "front.hits"]


@pytest.mark.parametrize("mode", ["kinematic", "physics"])
def test_a_guard_reads_the_second_fan(tmp_path: Path, mode: str) -> None:
    out = _run(tmp_path, APPROACH.format(mode=mode), "approach")
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    switch = [e for e in events if e["kind"] == "transition" and e["robot"] == 2]
    assert len(switch) == 1 and switch[0]["to"] == "halt"
    follower = [r for r in _rows(out) if r["robot"] == "2"]
    before = [float(r["front.nearest"]) for r in follower if float(r["t"]) < switch[0]["t"]]
    at = next(float(r["front.nearest"]) for r in follower if float(r["t"]) == switch[0]["t"])
    assert at < 0.4 and all(not d < 0.4 for d in before)  # NaN (nothing in range) never fires
    assert math.isnan(before[0])  # 1.35 m from the face: beyond the fan's 1 m at first


LAW = '''\
import numpy as np

from fctl.registry import register_law


@register_law("creep", slot="serial")
def creep(x, p):
    near = x.sensed["front.nearest"]
    return np.where(near < 0.3, 0.0, 0.1), np.zeros_like(near)
'''


def test_a_law_reads_the_second_fan(tmp_path: Path) -> None:
    (tmp_path / "creep.py").write_text(LAW, encoding="utf-8")
    text = 'use "creep.py"\n' + APPROACH.format(mode="kinematic").replace(
        "mode go: drive v=0.1 omega=0\nmode halt: drive v=0 omega=0 final\ngo -> halt when reading front.nearest < 0.4m\n", "creep\n"
    )
    rows = [r for r in _rows(_run(tmp_path, text, "creep")) if r["robot"] == "2"]
    mount = float(named_profile("ideal").obstacle_mount.x)
    # The law stopped the robot with its mount just under 0.3 m from the face (0.1 m/s ticks).
    face = float(rows[-1]["y"]) - 0.05 - mount
    assert 0.29 - 0.01 < face < 0.3 and float(rows[-1]["v"]) == 0.0


@pytest.mark.parametrize(
    ("text", "first"),
    [
        ("sensor obstacle fov=90deg", "t.mission:1:8: error: a sensor instance cannot be named 'obstacle'"),
        ("sensor front = neighbour", "t.mission:1:16: error: the neighbour sensor is the engine's own"),
        ("sensor front = obstacle rays=0", "t.mission:1:30: error: sensor front rays must be a whole number from 1 to"),
        ("sensor front = obstacle outage=2s..1s", "t.mission:1:32: error: sensor front outage the window ends before it starts"),
        ("sensor front = obstacle\nrobot 2: front rate=5Hz", "t.mission:2:16: error: sensor front rate is the team's"),
    ],
    ids=["short-form", "neighbour-instance", "rays", "window", "per-robot-rate"],
)
def test_fctl_check_locates_a_bad_second_fan(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, first: str) -> None:
    path = tmp_path / "t.mission"
    path.write_text(text + "\nteam 3\ndrive v=0\n", encoding="utf-8")
    assert main(["check", str(path)]) == 2
    captured = capsys.readouterr()
    errors = [line.replace(str(path), path.name) for line in (captured.out + captured.err).splitlines() if ": error: " in line]
    assert errors[0].startswith(first)
