"""`fctl run` end to end through a subprocess: files, column contract, exit codes, --set."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

CONTRACT = ["t", "robot", "target", "x", "y", "theta", "v", "omega", "mode"]

SERIAL = """\
mission cli_serial
world empty
robot ideal
dynamics kinematic
team 3 at (0, 0, 0), (-0.4, -0.6, 0.3), (-1.3, -1.1, -0.2)
leader v=0.1 omega=0
duration 12s
serial d0=0.8 beta0=0 k=0.5
expect no collision
expect lost == 0
"""


def fctl(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "fctl", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


@pytest.fixture
def mission(tmp_path):
    path = tmp_path / "serial.mission"
    path.write_text(SERIAL)
    return path


def _rows(run_dir):
    with open(run_dir / "trajectory.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_run_writes_the_contracted_files(mission, tmp_path):
    out = tmp_path / "out"
    r = fctl("run", str(mission), "--out", str(out), "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for name in ("trajectory.csv", "events.jsonl", "summary.json", "trajectory.png", "errors.png", "modes.png"):
        assert (out / name).is_file(), name
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[: len(CONTRACT)] == CONTRACT
    rows = _rows(out)
    assert {r["robot"] for r in rows} == {"1", "2", "3"}
    assert {(r["robot"], r["target"]) for r in rows} == {("1", "0"), ("2", "1"), ("3", "2")}
    summary = json.loads((out / "summary.json").read_text())
    for key in ("collisions", "min_robot_distance", "min_obstacle_distance", "lost_count", "final_errors", "seed", "wall_time", "mission_sha256", "versions", "expectations", "parameters"):
        assert key in summary, key
    assert summary["complete"] is True
    assert all(e["passed"] for e in summary["expectations"])
    for line in (out / "events.jsonl").read_text().splitlines():
        event = json.loads(line)
        assert {"t", "robot", "kind"} <= set(event)
    assert not list(out.glob("*.part"))


def test_failed_expectation_exits_1(mission, tmp_path):
    failing = tmp_path / "failing.mission"
    failing.write_text(SERIAL + "expect error < 0.000001 after 1s\n")
    r = fctl("run", str(failing), "--out", str(tmp_path / "f"), "--no-plots", "--quiet", cwd=tmp_path)
    assert r.returncode == 1
    assert "expectation failed" in r.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["run", "missing.mission"],
        ["run", "{mission}", "--set", "nosuchparam=1"],
        ["run", "{mission}", "--dynamics", "magic"],
        ["run"],
    ],
    ids=["missing-file", "unknown-set", "bad-choice", "no-mission"],
)
def test_usage_and_mission_errors_exit_2_without_traceback(mission, tmp_path, args):
    args = [a.replace("{mission}", str(mission)) for a in args]
    r = fctl(*args, "--out", str(tmp_path / "x"), cwd=tmp_path) if args[:1] == ["run"] and len(args) > 1 else fctl(*args, cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    assert "error" in r.stderr


def test_set_larger_k_converges_faster(mission, tmp_path):
    errors = {}
    for k in ("0.3", "1.5"):
        out = tmp_path / f"k{k}"
        r = fctl("run", str(mission), "--out", str(out), "--no-plots", "--quiet", "--set", f"k={k}", "--set", "duration=6", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        rows = [r for r in _rows(out) if r["robot"] == "3"]
        t = np.array([float(r["t"]) for r in rows])
        d = np.array([float(r["d"]) for r in rows])
        errors[k] = float(np.abs(d[t >= 3.0] - 0.8).max())
        summary = json.loads((out / "summary.json").read_text())
        assert summary["parameters"]
    assert errors["1.5"] < 0.5 * errors["0.3"]


def test_same_seed_gives_identical_files(mission, tmp_path):
    noisy = tmp_path / "noisy.mission"
    noisy.write_text(SERIAL + "neighbour noise_d=0.01 noise_beta=0.01\n")
    outs = []
    for name in ("a", "b"):
        out = tmp_path / name
        assert fctl("run", str(noisy), "--out", str(out), "--no-plots", "--quiet", "--seed", "3", cwd=tmp_path).returncode == 0
        outs.append(out)
    for f in ("trajectory.csv", "events.jsonl"):
        assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes()
    out_c = tmp_path / "c"
    assert fctl("run", str(noisy), "--out", str(out_c), "--no-plots", "--quiet", "--seed", "4", cwd=tmp_path).returncode == 0
    assert (out_c / "trajectory.csv").read_bytes() != (outs[0] / "trajectory.csv").read_bytes()
