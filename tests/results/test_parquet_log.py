"""Logging to Parquet (``trajectory parquet``, ``--trajectory parquet``): the same arrays, summary
and verdicts as trajectory.csv, every reader of a run reading either, the size warning."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.errors import ConfigError
from fctl.results import load_run
from fctl.results.record import OutputWriteError, RunWriter, trajectory_columns

pytest.importorskip("pyarrow")

# Four robots, 6 s, kinematic: every kind of clause that reads the trajectory (error, rms,
# min distance, mode at) and the summary's (collisions, lost, complete).
MISSION = """\
mission tiny_log
world empty
team 4 column spacing=0.8
leader v=0.1 omega=0.02
integration kinematic
duration 6s
rates control=20Hz
{extra}
mode follow: serial
mode hold: serial
follow -> hold when time >= 3s
expect no collision
expect lost == 0
expect complete
expect mode hold at 4s
expect error < 0.2 after 1s
expect rms error < 0.2 after 1s
expect min distance > 0.3
"""
ARRAYS = ("t", "robots", "target", "mode", *(c for c in trajectory_columns() if c not in ("t", "robot", "target", "mode")))
LOG_KEYS = ("wall_time", "trajectory")


def _mission(tmp_path: Path, extra: str = "") -> Path:
    path = tmp_path / "tiny.mission"
    path.write_text(MISSION.format(extra=extra))
    return path


def _run(tmp_path: Path, name: str, *args: str, extra: str = "") -> Path:
    out = tmp_path / name
    assert main(["run", str(_mission(tmp_path, extra)), "--out", str(out), "--no-plots", "--quiet", *args]) == 0
    return out


def _summary(out: Path) -> dict:
    data = json.loads((out / "summary.json").read_text())
    return {k: v for k, v in data.items() if k not in LOG_KEYS}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("log")
    return {
        "csv": _run(tmp, "csv"),
        "parquet": _run(tmp, "parquet", "--trajectory", "parquet"),
        "statement": _run(tmp, "statement", extra="trajectory parquet"),
        "slow": _run(tmp, "slow", "--trajectory", "parquet", "--set", "rates.log=2Hz"),
    }


def test_parquet_holds_the_csvs_arrays_bit_for_bit(runs):
    assert not (runs["parquet"] / "trajectory.csv").exists()
    a, b = load_run(runs["csv"]), load_run(runs["parquet"])
    assert b.trajectory_path.name == "trajectory.parquet" and b.mode_names == a.mode_names
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), name
    # The statement and the option are the same choice; only the summary says which file.
    assert (runs["statement"] / "trajectory.parquet").is_file()
    assert json.loads((runs["parquet"] / "summary.json").read_text())["trajectory"] == "parquet"
    assert "trajectory" not in json.loads((runs["csv"] / "summary.json").read_text())


def test_summary_and_verdicts_do_not_depend_on_the_format_or_the_log_rate(runs):
    csv = _summary(runs["csv"])
    assert _summary(runs["parquet"]) == csv
    # The statement's run differs in its mission's text (and hash) only.
    assert {k: v for k, v in _summary(runs["statement"]).items() if k != "mission_sha256"} == {k: v for k, v in csv.items() if k != "mission_sha256"}
    slow = _summary(runs["slow"])
    assert len(load_run(runs["slow"]).t) == 13 < len(load_run(runs["csv"]).t) == 121
    # A lower log rate: everything the engine measures in memory is the same, and so is every
    # verdict; the clauses that sample the trajectory report on the ticks it holds.
    for summary in (slow, csv):
        params = summary["parameters"]
        params.pop("overrides")
        params["rates"].pop("log_rate")
    assert {k: v for k, v in slow.items() if k != "expectations"} == {k: v for k, v in csv.items() if k != "expectations"}
    assert [(e["name"], e["status"]) for e in slow["expectations"]] == [(e["name"], e["status"]) for e in csv["expectations"]]
    assert all(e["status"] == "passed" for e in csv["expectations"])


def test_fctl_test_gives_the_same_verdicts_on_either_format(tmp_path, capsys):
    mission = _mission(tmp_path)
    verdicts = []
    for fmt in ("csv", "parquet"):
        assert main(["test", str(mission), "--out", str(tmp_path / fmt), "--trajectory", fmt]) == 0
        assert "PASS" in capsys.readouterr().out
        (summary,) = (tmp_path / fmt).rglob("summary.json")
        verdicts.append(json.loads(summary.read_text())["expectations"])
        assert summary.with_name(f"trajectory.{fmt}").is_file()
    assert verdicts[0] == verdicts[1] and len(verdicts[0]) == 7


def test_plot_view_and_export_read_a_parquet_run(runs, tmp_path):
    run = runs["parquet"]
    assert main(["plot", str(run), "--out", str(tmp_path / "fig")]) == 0
    assert (tmp_path / "fig" / "trajectory.png").stat().st_size > 1000
    assert main(["view", str(run), "-o", str(tmp_path / "view.html")]) == 0
    assert "tiny_log" in (tmp_path / "view.html").read_text()
    assert main(["export", str(run), "--format", "npz", "-o", str(tmp_path / "run.npz")]) == 0
    assert np.array_equal(np.load(tmp_path / "run.npz")["x"], load_run(runs["csv"]).x)
    # The run's own trajectory.parquet is never replaced; an export elsewhere is the same table.
    assert main(["export", str(run), "--format", "parquet", "--force"]) == 2
    assert main(["export", str(runs["csv"]), "--format", "parquet", "-o", str(tmp_path / "x.parquet")]) == 0
    from fctl.results.files import read_trajectory

    exported = read_trajectory(tmp_path / "x.parquet", load_run(runs["csv"]).mode_names)
    assert np.array_equal(exported[5]["d0"], load_run(run).d0, equal_nan=True)


def test_a_batch_of_parquet_runs_has_the_csv_batchs_results(tmp_path):
    import csv

    mission = _mission(tmp_path)
    rows = []
    for fmt in ("csv", "parquet"):
        out = tmp_path / fmt
        sweep = ["--set", "trajectory=parquet"] if fmt == "parquet" else []
        assert main(["batch", str(mission), "--seeds", "2", "--jobs", "1", "--no-plots", "--quiet", "--out", str(out), *sweep]) == 0
        with (out / "results.csv").open() as f:
            drop = ("run_id", "trajectory", "run_wall_time", "wall_time", "group", "group_size")
            rows.append([{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(f)])
    assert rows[0] == rows[1] and len(rows[0]) == 2
    assert float(rows[1][0]["error_rms_window"]) > 0  # read from trajectory.parquet


def test_a_large_expected_csv_warns_and_suggests_parquet_or_a_lower_rate(tmp_path, capsys):
    mission = _mission(tmp_path)
    args = ["run", str(mission), "--out", str(tmp_path / "w"), "--no-plots", "--duration", "1s"]
    assert main([*args, "--warn-output", "10kB"]) == 0  # a warning, not an error
    err = capsys.readouterr().err
    assert "warning: trajectory.csv would be about" in err and "over 10.0 kB" in err
    assert "--trajectory parquet" in err and "`rates log=" in err
    assert main([*args, "--warn-output", "1GB"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_parquet_without_pyarrow_is_refused_naming_the_extra(tmp_path, capsys, monkeypatch):
    out = tmp_path / "none"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    assert main(["run", str(_mission(tmp_path)), "--out", str(out), "--trajectory", "parquet", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "needs the pyarrow package" in err and "fctl[export]" in err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def _tick(writer: RunWriter, t: float) -> None:
    cols = {c: np.full(2, 0.25) for c in trajectory_columns() if c not in ("t", "robot", "target", "mode")}
    cols["lost"] = np.zeros(2, dtype=np.int64)
    writer.rows(t, cols, np.zeros(2, dtype=np.int64))


def test_the_parquet_file_appears_whole_when_closed_and_not_at_all_after_a_failed_write(tmp_path, monkeypatch):
    writer = RunWriter(tmp_path / "a", ["m"], (-1, 0), trajectory="parquet")
    _tick(writer, 0.0)
    _tick(writer, 0.05)
    assert not (tmp_path / "a" / "trajectory.parquet").exists()
    writer.close()  # as on an interrupt: the ticks logged so far, whole
    assert load_run(tmp_path / "a").t.tolist() == [0.0, 0.05] and not list((tmp_path / "a").glob("*.part"))

    writer = RunWriter(tmp_path / "b", ["m"], (-1, 0), trajectory="parquet")
    _tick(writer, 0.0)

    def full(*_args, **_kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(writer.trajectory.writer, "write_table", full, raising=False)
    writer.trajectory.pending_rows = 10**9  # the next tick writes a row group
    with pytest.raises(OutputWriteError):
        _tick(writer, 0.05)
    writer.finish({"complete": True}, {})
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["complete"] is False and "No space left" in summary["stopped"]
    assert not list((tmp_path / "b").glob("trajectory.parquet*"))


def test_a_damaged_parquet_trajectory_is_a_located_error(tmp_path):
    (tmp_path / "trajectory.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(ConfigError, match="not a Parquet file") as err:
        load_run(tmp_path)
    assert "trajectory.parquet" in str(err.value)


def test_the_trajectory_statement_takes_csv_or_parquet_only(tmp_path, capsys):
    assert main(["check", str(_mission(tmp_path, "trajectory xml"))]) == 2
    err = capsys.readouterr().err
    assert "tiny.mission:8:12: error: trajectory must be csv or parquet" in err
