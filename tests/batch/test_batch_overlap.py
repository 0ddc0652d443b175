"""What a batch does while its runs go on: the next groups start before the finished runs'
trajectories are read for results.csv, and a batch that draws nothing does not wait for its
fork server to load matplotlib."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

from fctl.batch import plan_batch, run_batch
from fctl.batch.plan import RunSpec
from fctl.batch.results import Measured, result_rows
from fctl.batch.scheduler import execute
from fctl.batch.worker import RunRecord

HERE = Path(__file__).resolve().parent
MISSION = "team 3 column spacing=0.8\nduration 2s\nserial d0=0.8\n"


def no_sweep(path: Path) -> tuple[tuple, tuple]:
    return (), ()


class Recording:
    """An executor that runs nothing: a group ends at the next wait; every call is logged."""

    slots = 1
    parallel = 1

    def __init__(self) -> None:
        self.log: list[str] = []
        self.pending: list[RunRecord] = []

    def submit_group(self, specs: Sequence[RunSpec], group: int) -> None:
        self.log.append(f"submit {group}")
        self.pending = [
            RunRecord(s.run_id, "ok", group=group, group_size=len(specs)) for s in specs
        ]

    def wait(self, timeout: float) -> list[RunRecord]:
        done, self.pending = self.pending, []
        return done

    def close(self) -> None:
        self.log.append("close")


def test_finished_runs_are_handed_over_after_the_next_group_started(tmp_path: Path) -> None:
    path = tmp_path / "m.mission"
    path.write_text(MISSION)
    specs = plan_batch([path], {}, (0, 1, 2, 3), plots=False, read_sweep=no_sweep)
    executor = Recording()
    final = execute(
        specs, executor, group=2, ended=lambda r: executor.log.append(f"ended {r.run_id}")
    )
    first, second = [s.run_id for s in specs[:2]], [s.run_id for s in specs[2:]]
    assert executor.log == [
        "submit 0",
        "submit 1",
        *(f"ended {r}" for r in first),
        "close",
        *(f"ended {r}" for r in second),
    ]
    assert [final[s.run_id].status for s in specs] == ["ok"] * 4


def test_results_take_the_metrics_measured_while_the_batch_ran(tmp_path: Path) -> None:
    path = tmp_path / "m.mission"
    path.write_text(MISSION)
    specs = plan_batch([path], {}, (0, 1), plots=False, read_sweep=no_sweep)
    result = run_batch(specs, tmp_path / "out", jobs=1, aggregate_plots=False)
    fresh = result_rows(specs, result.records, result.out_dir)
    assert all(isinstance(row["error_rms_window"], float) for row in fresh)
    measured = Measured(result.out_dir)
    for record in result.records:
        measured.note(record)
    assert result_rows(specs, result.records, result.out_dir, measured=measured.by_run) == fresh
    # What was measured is what the rows hold: the trajectory is not read again.
    taken = {r.run_id: {"error_rms_window": 12.5} for r in result.records}
    rows = result_rows(specs, result.records, result.out_dir, measured=taken)
    assert [row["error_rms_window"] for row in rows] == [12.5, 12.5]


def test_a_batch_that_draws_nothing_does_not_preload_matplotlib(tmp_path: Path) -> None:
    # A fresh interpreter: the fork server is per process, and this one's may already run. (A
    # drawing batch's server loads fctl.batch.preload_plots: only faster, so not run here too.)
    plots = "none"
    script = textwrap.dedent(
        f"""
        from pathlib import Path
        from batch_fakes import modules_runner
        from fctl.batch import plan_batch, run_batch
        mission = Path({str(tmp_path / "m.mission")!r})
        specs = plan_batch([mission], {{}}, (0,), plots={plots!r}, read_sweep=lambda p: ((), ()))
        run_batch(specs, Path({str(tmp_path / "out")!r}), jobs=1, runner=modules_runner, aggregate_plots=False)
        """
    )
    (tmp_path / "m.mission").write_text(MISSION)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), *sys.path]))
    subprocess.run([sys.executable, "-c", script], check=True, env=env, cwd=tmp_path, timeout=120)
    assert (tmp_path / "out" / "modules.log").read_text() == "False\n"
