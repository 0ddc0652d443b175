"""The README's example mission compiles, runs and meets its expectation (kinematic, to be quick)."""

import re
from pathlib import Path

from fctl.run import RunOptions, run_mission

ROOT = Path(__file__).resolve().parents[2]


def test_readme_example_mission_runs(tmp_path):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"A mission is a few lines of text:\n\n```\n(.*?)```", text, re.S)
    assert block
    mission = tmp_path / "readme.mission"
    mission.write_text(block.group(1))
    outcome = run_mission(mission, RunOptions(out_dir=tmp_path / "run", dynamics="kinematic", plots=False))
    assert outcome.kind == "ok", outcome.message
