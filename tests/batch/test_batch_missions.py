"""``fctl batch`` end to end on real missions: the sweep, resuming, mission errors, plots."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from fctl.cli import main


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def stamps(out: Path) -> dict[str, int]:
    """Modification time of every run's run.json: which runs a batch (re)wrote."""
    return {str(p.parent.relative_to(out)): p.stat().st_mtime_ns for p in out.glob("*/*/run.json")}


SWEEP = [
    "--set",
    "serial.d0=0.6,0.9",
    "--set",
    "k=0.5,1",
    "--set",
    "noise_d=0,0.02",
    "--seeds",
    "2",
]


def batch(mission: Path, out: Path, *extra: str) -> int:
    return main(
        [
            "batch",
            str(mission),
            *SWEEP,
            "--out",
            str(out),
            "--jobs",
            "2",
            "--no-plots",
            "--quiet",
            *extra,
        ]
    )


def test_a_2x2x2_sweep_with_2_seeds_runs_16_and_resumes(tiny_mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert batch(tiny_mission, out) == 0
    rows = read_csv(out / "results.csv")
    assert len(rows) == 16 and {r["status"] for r in rows} == {"ok"}
    assert rows[0]["run_id"] == "tiny/serial.d0=0.6,k=0.5,noise_d=0__seed=0"
    assert [r["seed"] for r in rows[:2]] == ["0", "1"]
    for row in rows:
        run = out / row["run_id"]
        summary = json.loads((run / "summary.json").read_text())
        assert summary["complete"] is True and summary["seed"] == int(row["seed"])
        assert (run / "trajectory.csv").stat().st_size > 0 and (run / "events.jsonl").exists()
        assert json.loads((run / "run.json").read_text())["spec"]["parameters"]["k"] == row["k"]
        assert (
            float(row["final_position_error_max"]) >= float(row["final_position_error_mean"]) >= 0
        )
    # The swept values reached the simulation: noise makes seeds differ, d0 moves the formation.
    traj = {r["run_id"]: (out / r["run_id"] / "trajectory.csv").read_bytes() for r in rows}
    assert len(set(traj.values())) == 16
    first = stamps(out)
    assert len(first) == 16

    assert batch(tiny_mission, out) == 0
    assert stamps(out) == first, "a rerun reuses every complete run"
    assert [r["attempts"] for r in read_csv(out / "results.csv")] == ["0"] * 16

    lost = rows[9]["run_id"]
    shutil.rmtree(out / lost)
    assert batch(tiny_mission, out) == 0
    again = stamps(out)
    assert {k for k in again if again[k] != first.get(k)} == {lost}
    assert len(read_csv(out / "results.csv")) == 16


def test_a_mission_error_fails_one_run_and_the_others_complete(
    tiny_mission: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = main(
        [
            "batch",
            str(tiny_mission),
            "--set",
            "k=1,-1",
            "--seeds",
            "0..1",
            "--out",
            str(out),
            "--no-plots",
            "--quiet",
        ]
    )
    assert code == 1
    rows = {(r["k"], r["seed"]): r for r in read_csv(out / "results.csv")}
    assert [rows[("1", s)]["status"] for s in ("0", "1")] == ["ok", "ok"]
    for s in ("0", "1"):
        bad = rows[("-1", s)]
        assert bad["status"] == "failed" and "k" in bad["reason"] and bad["attempts"] == "1"
    assert "failed: tiny/k=-1__seed=0" in capsys.readouterr().err


def test_the_sweep_declared_in_the_mission_is_used(tiny_mission: Path, tmp_path: Path) -> None:
    tiny_mission.write_text(
        tiny_mission.read_text() + "sweep serial.d0 in 0.6..0.8 step 0.2, seeds 0..1\n"
    )
    out = tmp_path / "out"
    assert (
        main(
            [
                "batch",
                str(tiny_mission),
                "--out",
                str(out),
                "--no-plots",
                "--quiet",
                "--duration",
                "1",
            ]
        )
        == 0
    )
    ids = [r["run_id"] for r in read_csv(out / "results.csv")]
    assert (
        len(ids) == 4 and ids[0].startswith("tiny/serial.d0=0.6") and ids[-1].endswith("__seed=1")
    )


def test_usage_errors_exit_2(tiny_mission: Path, tmp_path: Path) -> None:
    out = str(tmp_path / "out")
    assert main(["batch", str(tmp_path / "missing.mission"), "--out", out]) == 2
    assert main(["batch", str(tiny_mission), "--seeds", "3..1", "--out", out]) == 2
    assert main(["batch", str(tiny_mission), "--set", "seed=1,2", "--out", out]) == 2
    assert main(["batch", str(tiny_mission), "--jobs", "0", "--seeds", "1", "--out", out]) == 2
