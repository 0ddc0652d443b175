"""Expectations judged on a run directory written by hand (docs/architecture.md's format)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fctl.dsl.expectations import Bound, Complete, ModeAt
from fctl.expect import evaluate

COLUMNS = (
    "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
)


def row(
    t: float,
    robot: int,
    target: int,
    x: float,
    y: float,
    mode: str,
    d: float = 0.0,
    beta: float = 0.0,
    d0: float = 0.8,
    obstacle: float = 1.5,
) -> str:
    values = [
        t,
        robot,
        target,
        x,
        y,
        0.0,
        0.1,
        0.0,
        mode,
        d,
        beta,
        0.0,
        d,
        beta,
        0,
        d0,
        0.0,
        obstacle,
    ]
    return ",".join(str(v) for v in values)


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    """Three robots in a column, two ticks: robot 3 is 0.1 m short at t=0 and exact at t=1."""
    rows = [
        row(0.0, 1, 0, 0.0, 0.0, "cruise"),
        row(0.0, 2, 1, -0.8, 0.0, "cruise", d=0.8),
        row(0.0, 3, 2, -1.5, 0.0, "cruise", d=0.7, obstacle=0.4),
        row(1.0, 1, 0, 0.1, 0.0, "cruise"),
        row(1.0, 2, 1, -0.7, 0.0, "squeeze", d=0.8),
        row(1.0, 3, 2, -1.5, 0.0, "squeeze", d=0.8),
    ]
    (tmp_path / "trajectory.csv").write_text(
        COLUMNS + "\n" + "\n".join(rows) + "\n", encoding="utf-8"
    )
    events = [
        {"t": 0.5, "robot": 3, "kind": "target_lost"},
        {"t": 0.6, "robot": 3, "kind": "target_found"},
        {
            "t": 1.0,
            "robot": 2,
            "kind": "transition",
            "from": "cruise",
            "to": "squeeze",
            "guard": "obstacle",
            "values": {},
        },
        {
            "t": 1.0,
            "robot": 3,
            "kind": "transition",
            "from": "cruise",
            "to": "squeeze",
            "guard": "obstacle",
            "values": {},
        },
    ]
    (tmp_path / "events.jsonl").write_text(
        "\n".join(json.dumps(e) for e in events) + "\n{torn", encoding="utf-8"
    )
    summary = {"complete": True, "min_obstacle_distance": 0.35, "collisions": 0}
    (tmp_path / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    return tmp_path


CASES = [
    (Bound("no collision", "collisions", "==", 0), True, "0 collisions"),
    (Bound("lost == 0", "lost", "==", 0), False, "1 targets lost"),
    (
        Bound("lost == 0 after 0.55s", "lost", "==", 0, after=0.55),
        True,
        "0 targets lost after 0.55 s",
    ),
    (
        Bound("switches <= 1 of robot 2", "switches", "<=", 1, robot=2),
        True,
        "1 switches of robot 2",
    ),
    (Bound("error < 0.05", "error", "<", 0.05), False, "worst error 0.1 m (robot 3 at t=0 s)"),
    (Bound("error < 0.05 after 1s", "error", "<", 0.05, after=1.0), True, "worst error 0 m"),
    (Bound("error of robot 2 < 0.01", "error", "<", 0.01, robot=2), True, "robot 2"),
    (Bound("min distance > 0.75", "min_distance", ">", 0.75), False, "min distance 0.7 m"),
    (Bound("min distance > 0.6", "min_distance", ">", 0.6), True, "min distance 0.7 m"),
    (Bound("min obstacle distance > 0.3", "min_obstacle_distance", ">", 0.3), True, "0.35 m"),
    (ModeAt("mode squeeze at 1s", ("squeeze",), 1.0, robot=3), True, "at t=1 s in squeeze"),
    (ModeAt("mode squeeze at 0.9s", ("squeeze",), 0.9), False, "robot 1 in cruise"),
    (ModeAt("mode cruise at 0s", ("cruise",), 0.0), True, "at t=0 s in cruise"),
    (Complete("complete"), True, "the run completed"),
]


@pytest.mark.parametrize(("expectation", "passed", "words"), CASES, ids=[c[0].name for c in CASES])
def test_evaluate(run_dir: Path, expectation: object, passed: bool, words: str) -> None:
    (result,) = evaluate([expectation], run_dir)  # type: ignore[list-item]
    assert result.name == expectation.name  # type: ignore[attr-defined]
    assert result.passed is passed, result.detail
    assert words in result.detail


def test_missing_files_fail_with_a_reason(tmp_path: Path) -> None:
    results = evaluate([Complete("complete"), Bound("error < 1", "error", "<", 1.0)], tmp_path)
    assert [r.passed for r in results] == [False, False]
    assert "summary.json" in results[0].detail and "trajectory.csv" in results[1].detail


def test_min_obstacle_distance_falls_back_to_the_rays(run_dir: Path) -> None:
    (run_dir / "summary.json").write_text(json.dumps({"complete": False}), encoding="utf-8")
    (result,) = evaluate(
        [Bound("min obstacle distance > 0.5", "min_obstacle_distance", ">", 0.5)], run_dir
    )
    assert not result.passed and "0.4 m" in result.detail
