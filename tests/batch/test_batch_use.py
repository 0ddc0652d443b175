"""A user's law loaded by ``use`` in batches: every worker process (local and Ray) loads it.

The circle law (tests/user_code.py) lives in a temporary folder, not inside fctl/; each run's
trajectory must be its closed-form circle, and both backends must write the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from user_code import CIRCLE_LAW, circle_residual, write_user_files

from fctl.batch import plan_batch, run_batch

OMEGAS = ("0.5", "1")


def _specs(mission: Path) -> list:
    return plan_batch([mission], {"circle.omega": list(OMEGAS)}, (0,), plots=False)


def _check_circles(out: Path, specs: list) -> None:
    for spec, omega in zip(specs, OMEGAS, strict=True):
        residual = circle_residual(out / spec.run_id / "trajectory.csv", 0.2, float(omega), (0.0, -1.0))
        assert residual < 1e-9, spec.run_id


def test_a_user_law_runs_in_local_and_ray_batches(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray", reason="ray is not installed (pip install 'fctl[ray]')")
    mission = write_user_files(tmp_path)
    specs = _specs(mission)
    local = run_batch(specs, tmp_path / "local", jobs=2, aggregate_plots=False)
    assert [r.status for r in local.records] == ["ok", "ok"]
    _check_circles(tmp_path / "local", specs)
    on_ray = run_batch(specs, tmp_path / "ray", backend="ray", jobs=2, aggregate_plots=False)
    assert not ray.is_initialized()
    assert [r.status for r in on_ray.records] == ["ok", "ok"]
    _check_circles(tmp_path / "ray", specs)
    for spec in specs:
        a = (tmp_path / "local" / spec.run_id / "trajectory.csv").read_bytes()
        b = (tmp_path / "ray" / spec.run_id / "trajectory.csv").read_bytes()
        assert a == b


def test_the_mission_sha256_covers_the_used_file(tmp_path: Path) -> None:
    mission = write_user_files(tmp_path)
    before = _specs(mission)[0].mission_sha256
    assert _specs(mission)[0].mission_sha256 == before
    (tmp_path / "laws" / "circle.py").write_text(CIRCLE_LAW + "\n# tuned\n")
    assert _specs(mission)[0].mission_sha256 != before
    plain = tmp_path / "plain.mission"
    plain.write_text("serial\n")
    import hashlib

    assert plan_batch([plain], {}, (0,))[0].mission_sha256 == hashlib.sha256(b"serial\n").hexdigest()
