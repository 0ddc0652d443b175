"""The Ray backend: a real local Ray (2 CPUs) writes the same outputs as the local backend."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import pytest

from fctl.batch import plan_batch, run_batch

ray = pytest.importorskip("ray", reason="ray is not installed (pip install 'fctl[ray]')")

# Columns that measure the machine (or how runs were grouped), not the run.
TIMING = {"run_wall_time", "wall_time", "group", "group_size"}


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(fh)]


def test_ray_and_local_write_byte_identical_runs(tiny_mission: Path, tmp_path: Path) -> None:
    specs = plan_batch(
        [tiny_mission], {"serial.d0": ["0.6", "0.9"], "noise_d": ["0", "0.02"]}, (0, 1), plots=False
    )
    local = run_batch(specs, tmp_path / "local", jobs=2, aggregate_plots=False)
    on_ray = run_batch(specs, tmp_path / "ray", backend="ray", jobs=2, aggregate_plots=False)
    assert not ray.is_initialized(), "the Ray this batch started is shut down"
    assert [r.status for r in local.records] == [r.status for r in on_ray.records] == ["ok"] * 8
    for spec in specs:
        for name in ("trajectory.csv", "events.jsonl"):
            a = (tmp_path / "local" / spec.run_id / name).read_bytes()
            b = (tmp_path / "ray" / spec.run_id / name).read_bytes()
            assert a == b, f"{spec.run_id}/{name} differs between the backends"
    assert rows(local.results_csv) == rows(on_ray.results_csv)
    # Either backend reuses what the other wrote: run.json does not depend on the backend.
    assert run_batch(specs, tmp_path / "ray", jobs=2, aggregate_plots=False).reused == 8


def test_a_dead_ray_worker_fails_its_run_only(tmp_path: Path) -> None:
    mission = tmp_path / "tiny.mission"
    mission.write_text("parallel d0=0.8\n")
    # Ray workers import the injected runner from this folder; a Ray started here stays up.
    here = str(Path(__file__).parent)
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        logging_level=logging.WARNING,
        log_to_driver=False,
        runtime_env={"env_vars": {"PYTHONPATH": here}},
    )
    try:
        from batch_fakes import fake_runner

        specs = plan_batch(
            [mission],
            {"fail": ["none", "kill", "mission"]},
            (0,),
            plots=False,
            read_sweep=lambda p: ((), ()),
        )
        result = run_batch(
            specs,
            tmp_path / "out",
            backend="ray",
            retries=1,
            runner=fake_runner,
            aggregate_plots=False,
        )
        assert ray.is_initialized(), "a Ray the batch joined is left running"
    finally:
        ray.shutdown()
    ok, killed, bad = result.records
    assert (ok.status, bad.status, bad.attempts) == ("ok", "failed", 1)
    assert killed.status == "failed" and killed.attempts == 2
    assert killed.reason.startswith("worker died: ") and "Error" in killed.reason
