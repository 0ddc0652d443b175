"""Issue 10 item 8 through the command line: the new expect clauses check with located errors
and round-trip through ``fctl fmt``; clauses past the end of a shortened run are NOT EVALUATED
(exit 0, a status in summary.json); ``fctl test`` says when a mission has no expectations and
always reports collisions."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import parse_mission
from fctl.dsl.format import format_mission

SETTING = (
    "robot ideal\ndynamics kinematic\nteam at (0, 0), (-1, 0.2)\nleader v=0.1\n"
    "obstacle enabled=off\nduration 100s\nmode track: serial d0=0.8 k=0.5 final\n"
)

NEW_CLAUSES = [
    "expect error decays at rate 0.5 +- 5% over 2s..20s",
    "expect error of robot 2 decays at rate -log(1 - 0.5/50)*50 +- 0.2% over 1s..8s",
    "expect error of robot 2 == 2*0.8*sin(2.5deg) +- 1% after 25s",
    "expect error <= 0.8283*exp(-0.5*t) + 0.0001 over 0s..8s",
    "expect error == 0.05 +- 0.001 over 20s..30s",
    "expect rms error < 0.01 over 10s..20s",
]


@pytest.mark.parametrize("clause", NEW_CLAUSES)
def test_new_clauses_round_trip_through_fmt(clause: str) -> None:
    tree = parse_mission(SETTING + clause + "\n", "m.mission")
    text = format_mission(tree)
    assert clause in text.splitlines()
    assert parse_mission(text, "m.mission") == tree


# (clause, the text the error points at, what it says)
BAD = [
    ("expect error decays at rate 0.5 +- 5% over 20s..2s", "2s", "the window 20..2 s is empty"),
    ("expect error decays at rate 0 +- 5% over 2s..20s", "0 +-", "the rate must be positive"),
    ("expect error decays at rate -0.5 +- 5% over 2s..20s", "-0.5", "the rate must be positive"),
    ("expect error of robot 7 decays at rate 0.5 +- 5% over 2s..20s", "7", "robot 7 does not exist"),
    ("expect error of robot 1 == 0.1 +- 1% after 5s", "1 ==", "robot 1 is the leader"),
    ("expect error decays at rate 0.5 over 2s..20s", "expect", "a fitted rate needs a tolerance"),
    ("expect error < 0.1 +- 1% after 5s", "+-", "'+-' is the tolerance of '=='"),
    ("expect lost < t", "t\n", "its bound cannot depend on t"),
    ("expect lost decays at rate 0.5 +- 5% over 2s..20s", "expect", "only the errors and the Laplacian modes have a decay rate"),
    ("expect error == 0.1 +- 150% after 5s", "+-", "a relative tolerance is below 100%"),
    ("expect collisions == 0 over 2s..20s", "20s", "it takes no 'over' window"),
]


@pytest.mark.parametrize(("clause", "at", "words"), BAD, ids=[b[2] for b in BAD])
def test_malformed_clauses_get_located_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], clause: str, at: str, words: str
) -> None:
    path = tmp_path / "m.mission"
    path.write_text(SETTING + clause + "\n")
    where = f"8:{(clause + chr(10)).rindex(at) + 1}"
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr()
    text = err.out + err.err
    assert f"{path}:{where}: error: " in text and words in text, text


def test_clauses_past_the_end_of_a_shortened_run_are_not_evaluated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.mission"
    path.write_text(
        SETTING
        + "expect error < 1\n"
        + "expect mode track at 98s\n"
        + "expect error decays at rate 0.5 +- 50% over 1s..50s\n"
        + "expect error < 0.001 after 60s\n"
    )
    out = tmp_path / "run"
    code = main(["run", str(path), "--duration", "5", "--no-plots", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "PASS  expect error < 1" in printed
    assert printed.count("NOT EVALUATED") == 3
    assert "the clause is about t = 98 s, the run ends at t = 5 s" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert [e["status"] for e in summary["expectations"]] == ["passed"] + ["not_evaluated"] * 3
    assert [e["passed"] for e in summary["expectations"]] == [True, None, None, None]
    assert summary["expectations_passed"] is True
    # A clause that is evaluated and fails still fails the run.
    path.write_text(SETTING + "expect error < 0.01\nexpect mode track at 98s\n")
    assert main(["run", str(path), "--duration", "5", "--no-plots", "--out", str(out)]) == 1


RAM = (
    "dynamics kinematic\nteam at (0, 0), (-2, 0)\nleader v=0\nduration 8s\nobstacle enabled=off\n"
    "drive v=0.3\n"
)


def test_fctl_test_says_a_mission_has_no_expectations_and_reports_its_collisions(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "ram.mission"
    path.write_text(RAM)
    code = main(["test", str(path), "--out", str(tmp_path / "runs")])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert f"NONE  {path}  (no expectations: the run was not checked)" in printed
    assert "PASS" not in printed
    assert "warning: 1 collision in this run" in printed
    assert "0 passed, 0 failed, 1 without expectations" in printed


def test_fctl_test_reports_collisions_of_a_passing_mission(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "ram.mission"
    path.write_text(RAM + "expect complete\n")
    assert main(["test", str(path), "--out", str(tmp_path / "runs")]) == 0
    printed = capsys.readouterr().out
    assert f"PASS  {path}  (1 expectations)" in printed
    assert "warning: 1 collision in this run" in printed
