"""Issue 10 item 3: leader references as functions of t, through ``fctl check``, ``fmt`` and
``run``; the expression tree of ``fctl.scenario.timefn`` against numpy."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.dsl import parse_mission
from fctl.dsl.format import format_mission
from fctl.scenario import timefn


def _cli(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


@pytest.mark.parametrize(
    ("written", "canonical", "at_2s"),
    [
        ("0.3*sin(0.1*t)", "0.3*sin(0.1*t)", 0.3 * math.sin(0.2)),
        ("0.1 + 0.05 * cos( t )", "0.1 + 0.05*cos(t)", 0.1 + 0.05 * math.cos(2)),
        ("(1 - t) / (2 * t)", "(1 - t)/(2*t)", (1 - 2) / 4),
        ("1 - (t - 1)", "1 - (t - 1)", 1 - (2 - 1)),
        ("-(t + 1)*2", "-(t + 1)*2", -6.0),
        ("exp(-t/10s)*0.2", "exp(-t/10s)*0.2", math.exp(-0.2) * 0.2),
        ("min(t, 1, 3) + max(t, 0.5)", "min(t, 1, 3) + max(t, 0.5)", 1 + 2),
        ("abs(-t) + sqrt(t)", "abs(-t) + sqrt(t)", 2 + math.sqrt(2)),
        ("if(t<1s,0.1,-0.05)", "if(t < 1s, 0.1, -0.05)", -0.05),
        ("0.02*step(t - 1.5s)", "0.02*step(t - 1.5s)", 0.02),
        ("30deg/s*sin(pi*t/4s)", "30deg/s*sin(pi*t/4s)", math.radians(30)),
    ],
    ids=["sine", "spaces", "quotient", "nested-minus", "negation", "exp", "min-max",
         "abs-sqrt", "if", "step", "units-and-pi"],
)
def test_an_expression_parses_formats_and_evaluates(written: str, canonical: str, at_2s: float) -> None:
    mission = parse_mission(f"leader v=0.1 omega={written}\nserial\n", "t.mission")
    text = format_mission(mission)
    assert f"omega={canonical}\n" in text
    assert parse_mission(text, "t.mission") == mission  # fmt round-trips
    value = mission.statements[0].params[1].value
    assert timefn.evaluate(value.fn, 2.0) == pytest.approx(at_2s, rel=1e-12)
    times = np.array([0.5, 2.0, 3.0])
    assert timefn.evaluate(value.fn, times)[1] == pytest.approx(at_2s, rel=1e-12)


def test_plain_values_stay_plain() -> None:
    # A lone number, negative number or word is the value it always was, not an expression.
    mission = parse_mission("serial d0=-0.5 beta0=10deg\nneighbour lost=stop\n", "t.mission")
    params = [p.value for s in mission.statements for p in getattr(s, "params", ())]
    assert not any(type(v).__name__ == "Expression" for v in params)


LEADER = "robot ideal\ndynamics kinematic\nteam 2 column spacing=0.8\nduration 10s\n"


def test_a_leader_turning_at_a_rate_of_t_integrates_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "ramp.mission"
    path.write_text(LEADER + "leader v=0.2 omega=0.1*t\nserial\n")
    code, out = _cli(capsys, "run", path, "--no-plots", "--out", tmp_path / "run")
    assert code == 0, out
    with open(tmp_path / "run" / "trajectory.csv", newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["robot"] == "1"]
    assert [float(r["omega"]) for r in rows[:3]] == pytest.approx([0.0, 0.005, 0.01])
    # Each control tick holds omega(t_k) for dt = 0.05 s: the heading is their sum.
    dt = 0.05
    heading = sum(0.1 * k * dt * dt for k in range(200))
    wrapped = math.atan2(math.sin(heading), math.cos(heading))
    assert float(rows[-1]["theta"]) == pytest.approx(wrapped, abs=1e-9)
    assert {float(r["v"]) for r in rows} == {0.2}


def test_the_figure_eight_closes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = Path(__file__).resolve().parents[2] / "missions/examples/figure_eight.mission"
    code, out = _cli(capsys, "run", mission, "--no-plots", "--out", tmp_path / "run")
    assert code == 0, out
    with open(tmp_path / "run" / "trajectory.csv", newline="") as handle:
        leader = {r["t"]: r for r in csv.DictReader(handle) if r["robot"] == "1"}
    # Back at the start after each loop (a = J0's first zero, up to its 4 digits and the
    # zero-order hold), and the two loops on opposite sides of it.
    for t in ("40.0", "80.0"):
        assert math.hypot(float(leader[t]["x"]), float(leader[t]["y"])) < 0.01
    x20, y20 = float(leader["20.0"]["x"]), float(leader["20.0"]["y"])
    x60, y60 = float(leader["60.0"]["x"]), float(leader["60.0"]["y"])
    assert x20 > 1 and y20 > 1
    assert (x60, y60) == pytest.approx((-x20, -y20), abs=0.01)


@pytest.mark.parametrize(
    ("text", "column", "message"),
    [
        ("leader omega=0.1*sine(t)", 18, "unknown function 'sine' (did you mean sin?)"),
        ("leader omega=sin(t, 1)", 14, "sin takes 1 argument, got 2"),
        ("leader omega=min(t)", 14, "min takes at least 2 arguments, got 1"),
        ("leader omega=0.1*s", 18, "unknown name 's' in an expression"),
        ("leader omega=if(t, 1, 0)", 17, "the condition of if(...) is a comparison"),
        ("leader omega=sqrt(1 - t)", 14, "the leader's omega is not a finite number at t=1.05 s"),
        ("leader v=1/(t - 5)", 10, "the leader's v is not a finite number at t=5 s"),
        ("serial d0=0.8 + 0.1*t", 11, "serial d0 cannot be a function of the time t"),
        ("leader omega=sin(t)\nleader at 5s v=0.2", 1, "a leader whose v or omega is a function of t has no 'leader at' schedule"),
    ],
    ids=["unknown-function", "arity", "too-few", "unknown-name", "if-condition", "sqrt-negative",
         "division-by-zero", "not-a-leader-setting", "with-a-schedule"],
)
def test_bad_expressions_get_located_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, column: int, message: str
) -> None:
    path = tmp_path / "bad.mission"
    path.write_text(LEADER + text + "\nserial\n")
    code, out = _cli(capsys, "check", path)
    assert code == 2
    assert "Traceback" not in out
    line = 5 + (text.count("\n") if column == 1 else 0)
    assert f"{path}:{line}:{column}: error: {message}" in out


def test_a_constant_expression_is_a_number(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "c.mission"
    path.write_text(LEADER + "leader v=0.1*2\nserial d0=2*0.4 beta0=-(5deg)\n")
    code, out = _cli(capsys, "check", path)
    assert code == 0, out
    path.write_text(LEADER + "serial d0=0.4 - 1\n")
    code, out = _cli(capsys, "check", path)
    assert code == 2
    assert f"{path}:5:11: error: serial d0 must be positive, got -0.6" in out
