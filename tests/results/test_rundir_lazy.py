"""``open_run`` reads each file when first used; a torn last line is a write never finished."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fctl.dsl.expectations import Bound, Complete
from fctl.errors import ConfigError
from fctl.expect import evaluate
from fctl.results import load_run, open_run

HEADER = "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"


def _row(t: float, robot: int, x: float) -> str:
    target = robot - 1
    return f"{t},{robot},{target},{x},0,0,0,0,cruise,0.8,0,0,0.8,0,0,0.8,0,1.5"


def _write(folder: Path, trajectory: str, events: str = "") -> Path:
    folder.mkdir()
    (folder / "trajectory.csv").write_text(trajectory, encoding="utf-8")
    (folder / "events.jsonl").write_text(events, encoding="utf-8")
    (folder / "summary.json").write_text(json.dumps({"complete": True}), encoding="utf-8")
    return folder


def test_a_torn_last_row_is_left_out_and_the_rest_reads(tmp_path: Path) -> None:
    rows = [HEADER, _row(0, 1, 0), _row(0, 2, -0.8), _row(1, 1, 0.1), _row(1, 2, -0.7)]
    torn = "\n".join(rows) + "\n" + "2.0,1,0,0.2"  # the run stopped while writing tick 2
    run = load_run(_write(tmp_path / "r", torn, '{"t": 0.5, "robot": 2, "kind": "target_lost"}\n{"t": 1'))
    assert run.t.tolist() == [0.0, 1.0] and run.x[:, 1].tolist() == [-0.8, -0.7]
    assert len(run.events) == 1


def test_a_bad_row_that_is_not_the_last_is_still_an_error(tmp_path: Path) -> None:
    rows = [HEADER, "0,1,0,0.0,0,0", _row(1, 1, 0.1)]
    with pytest.raises(ConfigError, match="unreadable rows") as err:
        load_run(_write(tmp_path / "r", "\n".join(rows) + "\n"))
    assert err.value.path.endswith("trajectory.csv")


def test_open_run_reads_nothing_until_asked(tmp_path: Path) -> None:
    folder = _write(tmp_path / "r", "t,robot,x\n0,1,0\n")
    run = open_run(folder)
    assert run.summary == {"complete": True}
    with pytest.raises(ConfigError, match="missing column"):
        run.t  # noqa: B018 - reading the attribute reads the file
    # An expectation about the summary still has its verdict; one about the samples fails, located.
    complete, error = evaluate([Complete("c"), Bound("e", "error", "<", 1.0)], folder)
    assert complete.passed and not error.passed
    assert "trajectory.csv: header: " in error.detail and "missing column" in error.detail


def test_a_missing_events_file_fails_a_count_instead_of_counting_nothing(tmp_path: Path) -> None:
    folder = _write(tmp_path / "r", HEADER + "\n" + _row(0, 1, 0) + "\n")
    (folder / "events.jsonl").unlink()
    (result,) = evaluate([Bound("none", "collisions", "==", 0)], folder)
    assert not result.passed and "events.jsonl" in result.detail
