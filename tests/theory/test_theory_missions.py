"""Every theory mission (missions/theory/) meets its expectations in physics dynamics too.

The missions state rates and closed forms (``expect error decays at rate ...``, ``expect error ==
... +- ...``) rather than envelopes tuned to one integrator, so the same clauses must hold when
the ideal robot's wheels are simulated by PyBullet (``fctl test missions/theory --dynamics
physics``). Their own dynamics (kinematic) is ``tests/test_missions_run.py``. About a minute on
2 cores.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.run import RunOptions, run_mission

THEORY = Path(__file__).resolve().parents[2] / "missions" / "theory"
FILES = sorted(THEORY.glob("*.mission"))


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_theory_mission_holds_in_physics(path: Path, tmp_path: Path) -> None:
    outcome = run_mission(path, RunOptions(out_dir=tmp_path / "run", dynamics="physics", plots=False))
    assert outcome.summary.get("dynamics") == "physics"
    assert outcome.kind == "ok", outcome.message
    results = outcome.summary["expectations"]
    assert results and all(e["status"] == "passed" for e in results), results
