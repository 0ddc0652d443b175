"""Expectations that state theory: fitted decay rates, bounds that are functions of t, ``==``
with a tolerance, and clauses whose window lies past the end of the run (not evaluated).

Judged on a run directory written by hand: robot 2's error is 0.2 exp(-0.5 t), robot 3's
0.3 exp(-0.25 t), logged every 0.1 s from 0 to 10 s (robots on a line, beta = beta0 = 0, so the
error is d - d0 exactly).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fctl.dsl.expectations import Bound, Decay, ModeAt
from fctl.expect import evaluate
from fctl.scenario import timefn

COLUMNS = (
    "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
)
D0 = 0.8
TIMES = np.round(np.arange(0.0, 10.0 + 1e-9, 0.1), 10)
ERRORS = {2: (0.2, 0.5), 3: (0.3, 0.25)}  # robot -> (initial error, rate)


def _row(t: float, robot: int, d: float, mode: str = "track") -> str:
    target = robot - 1
    values = [t, robot, target, -robot, 0.0, 0.0, 0.1, 0.0, mode]
    values += [d, 0.0, 0.0, d, 0.0, 0, D0 if robot > 1 else 0.0, 0.0, 1.5]
    return ",".join(repr(v) if isinstance(v, float) else str(v) for v in values)


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    rows = []
    for t in TIMES:
        rows.append(_row(float(t), 1, 0.0))
        for robot, (e0, rate) in ERRORS.items():
            rows.append(_row(float(t), robot, D0 + e0 * math.exp(-rate * t)))
    (tmp_path / "trajectory.csv").write_text(COLUMNS + "\n" + "\n".join(rows) + "\n")
    (tmp_path / "events.jsonl").write_text("")
    (tmp_path / "summary.json").write_text(json.dumps({"complete": True, "collisions": 0}))
    return tmp_path


def _one(expectation: object, run_dir: Path):  # type: ignore[no-untyped-def]
    (result,) = evaluate([expectation], run_dir)  # type: ignore[list-item]
    return result


def test_a_fitted_rate_is_reported_per_robot_and_each_must_hold(run_dir: Path) -> None:
    result = _one(Decay("all", 0.5, 1.0, 9.0, 0.05), run_dir)
    assert result.status == "failed"
    assert "robot 2 0.5/s" in result.detail and "robot 3 0.25/s (off)" in result.detail


@pytest.mark.parametrize(("robot", "rate"), [(2, 0.5), (3, 0.25)])
def test_a_rate_of_one_robot_is_fitted_exactly_from_an_exact_exponential(
    run_dir: Path, robot: int, rate: float
) -> None:
    assert _one(Decay("r", rate, 1.0, 9.0, 1e-6, robot=robot), run_dir).passed is True
    # 1 % off is outside a 0.5 % tolerance, absolute tolerances read in 1/s.
    assert _one(Decay("r", rate * 1.01, 1.0, 9.0, 0.005, robot=robot), run_dir).passed is False
    assert _one(Decay("r", rate + 0.01, 1.0, 9.0, 0.011, relative=False, robot=robot), run_dir).passed


def test_a_window_past_the_end_is_not_evaluated(run_dir: Path) -> None:
    results = evaluate(
        [
            Decay("late fit", 0.5, 2.0, 20.0, 0.05),
            Bound("late bound", "error", "<", 0.1, after=12.0),
            Bound("late window", "error", "<", 0.1, after=1.0, until=10.5),
            ModeAt("late mode", ("track",), 98.0),
            Bound("inside", "error", "<", 0.31, after=0.0, until=10.0),
        ],
        run_dir,
    )
    assert [r.status for r in results] == ["not_evaluated"] * 4 + ["passed"]
    assert results[0].passed is None
    assert "the run ends at t = 10 s" in results[3].detail


def test_a_bound_may_be_a_function_of_t(run_dir: Path) -> None:
    t = timefn.Time()

    def envelope(rate: float, margin: float) -> timefn.Expr:
        decay = timefn.Call("exp", (timefn.BinOp("*", timefn.Num(-rate, ""), t),))
        return timefn.BinOp(
            "+", timefn.BinOp("*", timefn.Num(0.2, ""), decay), timefn.Num(margin, "")
        )

    holds = Bound("env", "error", "<=", 0.0, robot=2, fn=envelope(0.5, 1e-9))
    tighter = Bound("env", "error", "<=", 0.0, robot=2, fn=envelope(0.55, 1e-9), until=8.0)
    assert _one(holds, run_dir).passed is True
    result = _one(tighter, run_dir)
    assert result.passed is False and "bound" in result.detail and "over 0..8 s" in result.detail


def test_equality_holds_within_its_tolerance(run_dir: Path) -> None:
    at_5s = 0.2 * math.exp(-2.5)
    window = {"robot": 2, "after": 5.0, "until": 5.0}
    assert _one(Bound("eq", "error", "==", at_5s * 1.009, tolerance=0.01, relative=True, **window), run_dir).passed
    assert not _one(Bound("eq", "error", "==", at_5s * 1.011, tolerance=0.01, relative=True, **window), run_dir).passed
    assert _one(Bound("eq", "error", "==", at_5s + 1e-4, tolerance=2e-4, **window), run_dir).passed


def test_an_error_of_exactly_zero_fails_a_fit_with_the_reason(run_dir: Path) -> None:
    path = run_dir / "trajectory.csv"
    lines = path.read_text().splitlines()
    lines = [_row(5.0, 2, D0) if line.startswith("5.0,2,") else line for line in lines]
    path.write_text("\n".join(lines) + "\n")
    result = _one(Decay("r", 0.5, 1.0, 9.0, 0.05, robot=2), run_dir)
    assert result.passed is False and "error is 0 at t=5 s" in result.detail
