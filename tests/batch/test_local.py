"""The local backend with an injected runner: resuming, failures, kills, retries, results.csv."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest
from batch_fakes import fake_runner

from fctl.batch import plan_batch, run_batch
from fctl.batch.results import LEADING_METRICS


def no_sweep(path: Path) -> tuple[tuple, tuple]:
    return (), ()


@pytest.fixture
def mission(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.mission"
    path.write_text("parallel d0=0.8 until obstacle then serial d0=0.8\n")
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def calls(out: Path) -> list[str]:
    log = out / "calls.log"
    return log.read_text().split() if log.exists() else []


def sweep(mission: Path, **values: str) -> list:
    return plan_batch(
        [mission],
        {k: v.split(",") for k, v in values.items()},
        (0, 1),
        plots=False,
        read_sweep=no_sweep,
    )


def test_sweep_writes_every_run_and_a_rerun_reuses_them(mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    specs = sweep(mission, a="1,2", b="0.5,1.5", c="3,4")
    first = run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert len(specs) == 16 and first.count("ok") == 16 and first.ran == 16
    for spec in specs:
        run = out / spec.run_id
        assert json.loads((run / "summary.json").read_text())["complete"] is True
        record = json.loads((run / "run.json").read_text())
        assert record["status"] == "ok" and record["spec"] == spec.identity()
    rows = read_csv(first.results_csv)
    assert [r["run_id"] for r in rows] == [s.run_id for s in specs]
    assert sorted(calls(out)) == sorted(s.run_id for s in specs)

    again = run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert again.reused == 16 and again.ran == 0
    assert len(calls(out)) == 16, "nothing ran again"
    assert [r["status"] for r in read_csv(again.results_csv)] == ["ok"] * 16

    lost = specs[5]
    shutil.rmtree(out / lost.run_id)
    third = run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert calls(out)[16:] == [lost.run_id]
    assert third.reused == 15 and len(read_csv(third.results_csv)) == 16

    # A run whose summary says it did not complete is not reused either.
    summary = out / specs[0].run_id / "summary.json"
    summary.write_text(json.dumps({**json.loads(summary.read_text()), "complete": False}))
    run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert calls(out)[17:] == [specs[0].run_id]


def test_a_changed_mission_or_option_reruns_a_moved_one_does_not(
    mission: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    specs = sweep(mission, a="1")
    run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    moved = tmp_path / "elsewhere" / mission.name
    moved.parent.mkdir()
    moved.write_bytes(mission.read_bytes())
    assert (
        run_batch(
            sweep(moved, a="1"), out, jobs=2, runner=fake_runner, aggregate_plots=False
        ).reused
        == 2
    )
    mission.write_text(mission.read_text() + "# edited\n")
    run_batch(sweep(mission, a="1"), out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert len(calls(out)) == 4
    longer = plan_batch(
        [mission], {"a": ["1"]}, (0, 1), duration=3.0, plots=False, read_sweep=no_sweep
    )
    run_batch(longer, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert len(calls(out)) == 6


def test_failed_and_killed_runs_are_reported_and_the_others_complete(
    mission: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    specs = sweep(mission, fail="none,mission,kill,raise")
    result = run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    rows = {(r["fail"], r["seed"]): r for r in read_csv(result.results_csv)}
    assert len(rows) == 8
    for seed in ("0", "1"):
        assert rows[("none", seed)]["status"] == "ok"
        assert rows[("mission", seed)]["status"] == "failed"
        assert "error: fail: not a valid value" in rows[("mission", seed)]["reason"]
        assert rows[("kill", seed)]["status"] == "failed"
        assert rows[("kill", seed)]["reason"].startswith("worker died: killed by SIGKILL")
        assert rows[("raise", seed)]["reason"] == "RuntimeError: the fake runner was asked to raise"
        assert rows[("kill", seed)]["final_position_error_mean"] == ""
    killed = out / rows[("kill", "0")]["run_id"]
    assert json.loads((killed / "run.json").read_text())["status"] == "failed"
    assert "Traceback" in (out / rows[("raise", "0")]["run_id"] / "traceback.txt").read_text()

    # A rerun leaves the finished runs alone and tries the failed ones again.
    run_batch(specs, out, jobs=2, runner=fake_runner, aggregate_plots=False)
    assert len(calls(out)) == 8 + 6


def test_retries_rerun_crashes_but_not_mission_errors(mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    specs = sweep(mission, fail="flaky,kill,mission")
    result = run_batch(specs, out, jobs=2, runner=fake_runner, retries=2, aggregate_plots=False)
    rows = {(r["fail"], r["seed"]): r for r in read_csv(result.results_csv)}
    for seed in ("0", "1"):
        assert (rows[("flaky", seed)]["status"], rows[("flaky", seed)]["attempts"]) == ("ok", "2")
        assert (rows[("kill", seed)]["status"], rows[("kill", seed)]["attempts"]) == ("failed", "3")
        assert (rows[("mission", seed)]["status"], rows[("mission", seed)]["attempts"]) == (
            "failed",
            "1",
        )
    assert len(calls(out)) == 2 * (2 + 3 + 1)


def test_a_run_past_the_timeout_is_killed(mission: Path, tmp_path: Path) -> None:
    specs = plan_batch(
        [mission], {"fail": ["hang", "none"]}, (0,), plots=False, read_sweep=no_sweep
    )
    result = run_batch(
        specs, tmp_path / "out", jobs=2, timeout=1.0, runner=fake_runner, aggregate_plots=False
    )
    assert [(r.status, r.reason) for r in result.records] == [
        ("failed", "timed out after 1 s"),
        ("ok", ""),
    ]


def test_results_csv_columns_and_exact_numbers(mission: Path, tmp_path: Path) -> None:
    specs = sweep(mission, a="1,2", fail="none,kill")
    result = run_batch(specs, tmp_path / "out", jobs=2, runner=fake_runner, aggregate_plots=False)
    with result.results_csv.open(newline="") as fh:
        header = next(csv.reader(fh))
    assert header[:12] == [
        "run_id",
        "mission",
        "a",
        "fail",
        "seed",
        "status",
        "reason",
        "attempts",
        "run_wall_time",
        "group",
        "group_size",
        "complete",
    ]
    metrics = header[11:]
    assert metrics[: len([m for m in LEADING_METRICS if m in metrics])] == [
        m for m in LEADING_METRICS if m in metrics
    ]
    assert {
        "mode_time_parallel",
        "mode_time_serial",
        "switches_total",
        "final_position_error_max",
    } <= set(metrics)
    rows = read_csv(result.results_csv)
    # Plan order: (a=1, none, seed 0), (1, none, 1), (1, kill, 0), ...
    ok, killed = rows[1], rows[2]
    assert (ok["a"], ok["fail"], ok["seed"]) == ("1", "none", "1")
    err = 0.1 * 1 + 0.01 * 1
    assert float(ok["final_position_error_max"]) == 2 * err
    assert float(ok["final_position_error_mean"]) == (err + 2 * err) / 2
    assert (
        ok["switches_total"] == "3"
        and ok["lost_count"] == "1"
        and ok["min_obstacle_distance"] == ""
    )
    assert float(ok["mode_time_parallel"]) == 3.0
    assert (killed["fail"], killed["status"], killed["complete"]) == ("kill", "failed", "")


def test_spawn_where_there_is_no_fork_server(
    mission: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import fctl.batch.local as local

    monkeypatch.setattr(local.multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    assert local._context().get_start_method() == "spawn"
    specs = plan_batch(
        [mission], {"fail": ["none", "kill"]}, (0,), plots=False, read_sweep=no_sweep
    )
    result = run_batch(specs, tmp_path / "out", jobs=2, runner=fake_runner, aggregate_plots=False)
    assert [r.status for r in result.records] == ["ok", "failed"]
    assert result.records[1].reason.startswith("worker died: killed by SIGKILL")
