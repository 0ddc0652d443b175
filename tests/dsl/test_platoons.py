"""Platoons: the sub-formation tree, the heads' own set-points, and a 1000-robot run."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fctl
from fctl.dsl import compile_text

ROOT = Path(__file__).resolve().parents[2]


def test_platoon_graph_and_head_setpoints():
    c = compile_text("team 9 platoons size=3 spacing=1 head_beta0=60deg\nserial d0=0.8\n")
    assert c.scenario.team.targets == (-1, 0, 1, 0, 3, 4, 3, 6, 7)
    heads = {(i, k): v for i, k, v in c.scenario.team.setpoints}
    assert set(heads) == {(3, "serial.beta0"), (3, "serial.d0"), (6, "serial.beta0"), (6, "serial.d0")}
    assert heads[(3, "serial.beta0")] == math.radians(60)
    assert heads[(3, "serial.d0")] == 1 / math.sin(math.radians(60))


def test_platoons_hold_their_shape():
    c = compile_text(
        "team 12 platoons size=4 spacing=0.8\ndynamics kinematic\nduration 20s\n"
        "leader v=0.1 omega=0.02\nserial d0=0.8 k=0.5\n"
    )
    r = fctl.simulate(c.scenario)
    assert r.summary["collisions"] == 0 and r.summary["lost_count"] == 0
    heads = [4, 8]
    # Heads sit at their own bearing, cheap followers right behind their predecessor.
    np.testing.assert_allclose(r.beta[-1, heads], math.radians(80), atol=0.02)
    members = [i for i in range(1, 12) if i not in heads]
    np.testing.assert_allclose(r.beta[-1, members], 0.0, atol=0.02)
    np.testing.assert_allclose(r.d[-1, members], 0.8, atol=0.01)


# Runs fctl's CLI in a child and reports that process's own peak resident memory (VmHWM):
# ru_maxrss of children would be the largest of every child this test process ever waited for.
_CHILD = (
    "import sys\n"
    "from fctl.cli import main\n"
    "rc = main(sys.argv[1:])\n"
    "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM:')][0]\n"
    "print('PEAK_KB', hwm.split()[1], file=sys.stderr)\n"
    "sys.exit(rc)\n"
)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="peak memory is read from /proc")
def test_thousand_robots_run_with_bounded_memory(tmp_path):
    # The shipped 1000-robot mission, shortened.
    mission = ROOT / "missions" / "examples" / "thousand_platoons.mission"
    r = subprocess.run(
        [sys.executable, "-c", _CHILD, "run", str(mission), "--duration", "3", "--no-plots", "--quiet", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    peak_mb = int(r.stderr.split("PEAK_KB")[1].split()[0]) / 1024
    # Measured ~146 MB for 100 ticks and ~147 MB for 10 000 (bench/README.md); the bound leaves
    # room for allocator and library differences.
    assert peak_mb < 400, peak_mb
