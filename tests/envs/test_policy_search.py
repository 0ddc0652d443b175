"""The worked policy search of docs/envs.md, in its CI form: a few short iterations learn."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")

SCRIPT = Path(__file__).resolve().parents[2] / "missions" / "examples" / "learning" / "policy_search.py"


def test_short_search_improves_the_return_and_writes_its_figure(tmp_path: Path) -> None:
    out = tmp_path / "figures" / "policy_search.png"
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--short", "--iterations", "4", "--out", str(out)],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 10_000
    record = json.loads(out.with_suffix(".json").read_text())
    curve = record["curve"]
    assert len(curve) == 4
    # Population of 8 plus one evaluation episode per iteration, 100 ticks each.
    assert [r["env_steps"] for r in curve] == [900, 1800, 2700, 3600]
    first, last = curve[0]["mean_return"], curve[-1]["mean_return"]
    # Returns are negative: the last population's summed error at most 3/4 of the first's.
    assert last > first + 0.25 * abs(first), (first, last)
    assert record["builtin_return"] < 0
    assert f"after {curve[-1]['env_steps']} env steps" in done.stdout
