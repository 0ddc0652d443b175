"""Every shipped mission runs in its own dynamics and meets all of its expectations.

This is ``fctl test missions/`` inside the test suite (about a minute on 2 cores): the paper's
figures, the theory missions and the examples are tests, not only demos.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from swarm_support import runnable

from fctl.run import RunOptions, run_mission

MISSIONS = Path(__file__).resolve().parents[1] / "missions"
FILES = runnable(sorted(MISSIONS.rglob("*.mission")))


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(MISSIONS)) for p in FILES])
def test_shipped_mission_meets_its_expectations(path, tmp_path):
    outcome = run_mission(path, RunOptions(out_dir=tmp_path / "run", plots=False))
    assert outcome.kind == "ok", outcome.message
    assert outcome.summary["complete"] is True
    assert outcome.summary["expectations"], "a shipped mission states what it shows"
