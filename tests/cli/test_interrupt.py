"""SIGINT / SIGTERM mid-run: valid partial files, summary marked incomplete, no .part left."""

import csv
import json
import signal
import subprocess
import sys
import time

import pytest

LONG = """\
mission long_run
world empty
robot ideal
dynamics kinematic
team 4 column spacing=0.8
leader v=0.1 omega=0.02
duration 100000s
serial d0=0.8 k=0.5
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupt_leaves_valid_partial_outputs(tmp_path, sig):
    mission = tmp_path / "long.mission"
    mission.write_text(LONG)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fctl", "run", str(mission), "--out", str(out), "--no-plots", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # Wait until the run is streaming rows, then interrupt it.
    deadline = time.monotonic() + 60
    part = out / "trajectory.csv.part"
    while time.monotonic() < deadline and not (part.exists() and part.stat().st_size > 20000):
        time.sleep(0.1)
    assert part.exists(), "the run never started writing"
    # Rows already on disk when the signal is sent (the header line aside) must all be kept.
    streamed = part.read_bytes().count(b"\n") - 1
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert streamed >= 100 and len(rows) >= streamed, (streamed, len(rows))
    assert len(rows) % 4 == 0  # whole ticks only: one row per robot
    for row in rows:
        assert None not in row.values()
        float(row["x"]), float(row["theta"])
    assert summary["ticks"] * 4 >= len(rows)
    for line in (out / "events.jsonl").read_text().splitlines():
        json.loads(line)
    assert not list(out.glob("*.part"))
