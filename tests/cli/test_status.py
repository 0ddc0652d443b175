"""Run outcomes are kinds in the library and exit statuses only in the command line."""

from __future__ import annotations

from pathlib import Path
from typing import get_args

from fctl.cli.status import EXIT_STATUS, exit_status
from fctl.run import RunKind, RunOptions, RunOutcome, run_mission


def test_every_kind_has_its_documented_exit_status() -> None:
    assert set(EXIT_STATUS) == set(get_args(RunKind))
    statuses = {k: exit_status(RunOutcome(k, None, {})) for k in get_args(RunKind)}
    assert statuses == {"ok": 0, "expectation_failed": 1, "failed": 1, "usage_error": 2}


def test_a_mission_error_is_a_usage_error_outcome_not_an_exit(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mission"
    bad.write_text("mission bad\nduration: banana\n", encoding="utf-8")
    outcome = run_mission(bad, RunOptions(out_dir=tmp_path / "out", plots=False))
    assert outcome.kind == "usage_error" and not outcome.ok
    assert str(bad) in outcome.message and "error" in outcome.message
    assert not (tmp_path / "out").exists()
