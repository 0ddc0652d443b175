"""The run-directory writer: atomic files, whole rows, no stale outputs."""

import json

import numpy as np

from fctl.record import TRAJECTORY_COLUMNS, RunWriter


def test_a_new_run_clears_an_old_runs_outputs_and_renames_only_when_closed(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps({"complete": True}))
    (tmp_path / "trajectory.csv").write_text("old\n")
    writer = RunWriter(tmp_path, ["m"], (-1, 0))
    assert not (tmp_path / "summary.json").exists()
    assert not (tmp_path / "trajectory.csv").exists()
    cols = {c: np.zeros(2) for c in TRAJECTORY_COLUMNS if c not in ("t", "robot", "target", "mode")}
    cols["lost"] = np.zeros(2, dtype=np.int64)
    writer.rows(0.1, cols, np.zeros(2, dtype=np.int64))
    assert (tmp_path / "trajectory.csv.part").exists() and not (tmp_path / "trajectory.csv").exists()
    writer.close()
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert lines[0] == ",".join(TRAJECTORY_COLUMNS)
    assert lines[1].startswith("0.1,1,0,") and lines[2].startswith("0.1,2,1,")
    assert not list(tmp_path.glob("*.part"))
