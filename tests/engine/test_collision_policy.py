"""Issue 10 item 5: what a robot in contact does, ``collisions log|stop``, through ``fctl run``,
``check`` and ``fmt``; the default (stop in kinematic dynamics) and the summary that reports it."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import compile_text, parse_mission
from fctl.dsl.format import format_mission

RADIUS = 0.128  # robots/diffdrive.yaml
SPEED = 0.3
DT = 0.05
# Robot 2 drives at robot 1, which stands; they touch after (2 - 2 r) / v = 5.8 s.
RAM = (
    "dynamics kinematic\nteam at (0, 0), (-2, 0)\nleader v=0\nduration 8s\nobstacle enabled=off\n"
    f"drive v={SPEED}\n"
)
# Robot 2 drives into the wall of worlds/wall.yaml (its face is at y = -2.4 near x = 12.3).
WALL = (
    "dynamics kinematic\nworld wall\nteam at (0, 2), (11.5, -2.2, -90deg)\nleader v=0\n"
    f"duration 4s\nobstacle enabled=off\nneighbour range=100\ndrive v={SPEED}\n"
)


def _run(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> tuple[dict, list[dict], list[dict]]:
    path = tmp_path / "m.mission"
    path.write_text(text)
    code = main(["run", str(path), "--no-plots", "--out", str(tmp_path / "run")])
    captured = capsys.readouterr()
    assert code == 0, captured.out + captured.err
    run = tmp_path / "run"
    summary = json.loads((run / "summary.json").read_text())
    events = [json.loads(line) for line in (run / "events.jsonl").read_text().splitlines()]
    with open(run / "trajectory.csv", newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["robot"] == "2"]
    return summary, events, rows


def test_by_default_a_kinematic_robot_stops_at_contact(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    summary, events, rows = _run(tmp_path, capsys, RAM)
    assert summary["on_collision"] == "stop"
    assert summary["stopped"] == [1, 2]
    assert summary["collisions"] == 1
    kinds = [(e["kind"], e["robot"]) for e in events]
    assert kinds == [("collision", 1), ("stopped", 1), ("stopped", 2)]
    hit = events[0]["t"]
    # It stops within one tick of travel of the contact and stays there.
    assert summary["min_robot_distance"] > 2 * RADIUS - SPEED * DT
    after = [r for r in rows if float(r["t"]) >= hit]
    assert len(after) > 10
    assert {(r["x"], r["y"], r["v"]) for r in after} == {(after[0]["x"], after[0]["y"], "0.0")}


def test_collisions_log_lets_robots_pass_through(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    summary, events, rows = _run(tmp_path, capsys, RAM + "collisions log\n")
    assert summary["on_collision"] == "log"
    assert summary["stopped"] == []
    assert [e["kind"] for e in events if e["kind"] in ("collision", "stopped")] == ["collision"]
    assert summary["min_robot_distance"] < 0.01  # the centres met
    assert float(rows[-1]["x"]) > 0.0  # and robot 2 drove on, through robot 1


def test_a_robot_stops_at_a_wall(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    summary, events, rows = _run(tmp_path, capsys, WALL + "collisions stop\n")
    assert summary["stopped"] == [2]
    assert [e["with"] for e in events if e["kind"] == "collision"] == ["obstacle"]
    assert summary["min_obstacle_distance"] > -SPEED * DT
    assert float(rows[-1]["v"]) == 0.0 and float(rows[-1]["y"]) == float(rows[-5]["y"])


def test_physics_keeps_pybullets_contacts_by_default() -> None:
    assert compile_text("serial\n").scenario.collision_policy == "log"
    assert compile_text("dynamics kinematic\nserial\n").scenario.collision_policy == "stop"
    assert compile_text("collisions stop\nserial\n").scenario.collision_policy == "stop"
    assert compile_text("dynamics kinematic\nserial\n", overrides={"collisions": "log"}).scenario.collision_policy == "log"


@pytest.mark.parametrize("policy", ["log", "stop"])
def test_collisions_round_trips_through_fmt(policy: str) -> None:
    mission = parse_mission(f"collisions {policy}\nserial\n", "t.mission")
    text = format_mission(mission)
    assert text.splitlines()[0] == f"collisions {policy}"
    assert parse_mission(text, "t.mission") == mission


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ("collisions halt", "1:12", "collisions must be log or stop, got halt"),
        ("collisions 1", "1:12", "collisions is 'log' or 'stop'"),
        ("collisions stop\ncollisions log", "2:1", "'collisions' is given twice (first at line 1)"),
    ],
    ids=["bad-word", "not-a-word", "twice"],
)
def test_bad_collision_settings_are_located(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, where: str, message: str
) -> None:
    path = tmp_path / "bad.mission"
    path.write_text(text + "\nserial\n")
    code = main(["check", str(path)])
    out = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in out.out + out.err
    assert f"{path}:{where}: error: {message}" in out.out + out.err


def test_radius_is_the_profiles() -> None:
    assert math.isclose(compile_text("serial\n").scenario.robot.radius, RADIUS)
