"""Issue 13, defects 13-15, 17, 18 and 20-23: crashes, hangs and unbounded work where a located
error with exit 2 (or, for a full disk, a clean stop with exit 1) belongs."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest
from cli_support import TINY, cli, write_mission


def _no_traceback(r) -> None:
    assert "Traceback" not in r.err and "Traceback" not in r.out


@pytest.mark.parametrize(
    ("line", "words"),
    [
        ('world "."', "names a folder"),
        ('world "/"', "names a folder"),
        ('robot "./"', "names a folder"),
        ('world "~nosuchuser/x"', "no such user's home folder"),
    ],
    ids=["world-dot", "world-root", "robot-dot-slash", "no-such-user"],
)
def test_folder_and_home_references_are_located_errors(tmp_path, capsys, line, words):
    # Defect 13.
    text = line + "\n" + TINY.replace("world empty\n", "").replace("robot ideal\n", "")
    r = cli(capsys, "check", write_mission(tmp_path, text=text))
    assert r.code == 2, r.err
    assert "tiny.mission:1:1: error:" in r.err and words in r.err
    _no_traceback(r)


def test_a_folder_world_through_set_is_a_located_error(tmp_path, capsys):
    r = cli(capsys, "check", write_mission(tmp_path), "--set", 'world="."')
    assert r.code == 2 and "names a folder" in r.err and "(from --set world=" in r.err


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["check", "{m}", "--set", "rates.log=5e-324"], "rates log must be a rate from 0.001"),
        (["run", "{m}", "--set", "rates.control=5e-324"], "rates control must be a rate from 0.001"),
        (["check", "{m}", "--set", "rates.control=0.001", "--set", "rates.physics=100000"], "not a whole number of control periods"),
        (["check", "{m}", "--set", "rates.control=1", "--set", "rates.physics=100000"], "more than 10000 physics steps"),
        (["run", "{m}", "--set", "rates.control=0.3", "--duration", "5"], "5 s is not a whole number of control periods"),
        (["run", "{m}", "--set", "rates.control=1e-300"], "must be a rate from 0.001"),
    ],
    ids=["log-denormal", "control-denormal", "slow-control", "physics-per-tick", "rounded-duration", "control-1e-300"],
)
def test_denormal_and_extreme_rates_are_refused(tmp_path, capsys, args, words):
    # Defect 14: overflow, a crash after a clean check, a run that never ends, 6.67 s
    # simulated for a 5 s mission, nothing simulated yet "complete".
    mission = write_mission(tmp_path)
    argv = [a.replace("{m}", str(mission)) for a in args]
    if argv[0] == "run":
        argv += ["--out", str(tmp_path / "o"), "--no-plots", "--quiet"]
    r = cli(capsys, *argv)
    assert r.code == 2, (r.out, r.err)
    assert words in r.err and "tiny.mission:" in r.err
    _no_traceback(r)
    assert not (tmp_path / "o" / "summary.json").exists()


@pytest.mark.parametrize("where", ["world", "profile"])
def test_a_400_digit_integer_is_a_located_error(tmp_path, capsys, where):
    # Defect 15: OverflowError.
    folder = tmp_path / "m"
    folder.mkdir()
    huge = "9" * 400
    if where == "world":
        (folder / "w.yaml").write_text(f"name: w\ncylinders:\n  - {{center: [{huge}, 0], radius: 1, height: 1}}\n")
        text = TINY.replace("world empty", 'world "w.yaml"')
        key = "w.yaml: cylinders[0].center[0]"
    else:
        profile = (Path(__file__).parents[2] / "robots" / "ideal.yaml").read_text()
        lines = [f"radius: {huge}" if line.startswith("radius:") else line for line in profile.splitlines()]
        (folder / "p.yaml").write_text("\n".join(lines) + "\n")
        for urdf in ("diffdrive.urdf", "diffdrive_kinematic.urdf"):
            (folder / urdf).write_text((Path(__file__).parents[2] / "robots" / urdf).read_text())
        text = TINY.replace("robot ideal", 'robot "p.yaml"')
        key = "p.yaml: radius"
    r = cli(capsys, "check", write_mission(folder, text=text))
    assert r.code == 2 and key in r.err and "finite" in r.err
    _no_traceback(r)


@pytest.fixture
def run_dir(tmp_path, capsys) -> Path:
    out = tmp_path / "run"
    assert cli(capsys, "run", write_mission(tmp_path), "--out", out, "--no-plots", "--quiet").code == 0
    return out


def _damage_non_utf8(d: Path) -> None:
    (d / "trajectory.csv").write_bytes((d / "trajectory.csv").read_bytes() + b"\xff\xfe,1\n")


def _damage_huge_t(d: Path) -> None:
    lines = (d / "trajectory.csv").read_text().splitlines()
    lines[-1] = "1e300" + lines[-1][lines[-1].index(",") :]
    (d / "trajectory.csv").write_text("\n".join(lines) + "\n")


def _damage_radius(d: Path) -> None:
    scene = json.loads((d / "scene.json").read_text())
    scene["robot"]["radius"] = 1e300
    (d / "scene.json").write_text(json.dumps(scene))


def _damage_symlink(d: Path) -> None:
    secret = d.parent / "secret.txt"
    secret.write_text("the first line of someone else's file\n")
    (d / "trajectory.csv").unlink()
    (d / "trajectory.csv").symlink_to(secret)


_DAMAGES = [
    (_damage_non_utf8, "not UTF-8"),
    (_damage_huge_t, "trajectory.csv: t: error: holds a value beyond"),
    (_damage_radius, "scene.json: robot.radius"),
    (_damage_symlink, "is a symbolic link"),
]
_IDS = ["non-utf8", "t-1e300", "radius-1e300", "symlink"]


@pytest.mark.parametrize(
    ("command", "damage", "words"),
    [
        pytest.param(command, damage, words, id=f"{command}-{name}")
        for command in ("plot", "render", "graph")
        for (damage, words), name in zip(_DAMAGES, _IDS, strict=True)
        # graph reads the events and the trajectory only, never scene.json
        if not (command == "graph" and damage is _damage_radius)
    ],
)
def test_damaged_run_folders_are_located_errors(run_dir, tmp_path, capsys, command, damage, words):
    # Defect 17.
    damage(run_dir)
    argv = {
        "plot": ["plot", run_dir, "--out", tmp_path / "figs"],
        "render": ["render", run_dir, "--out", tmp_path / "frames"],
        "graph": ["graph", tmp_path / "tiny.mission", "--run", run_dir, "-o", tmp_path / "g.dot"],
    }[command]
    r = cli(capsys, *argv)
    assert r.code == 2, (r.out, r.err)
    assert words in r.err
    assert "someone else's" not in r.err
    _no_traceback(r)


def test_render_refuses_a_stride_of_too_many_frames(run_dir, tmp_path, capsys):
    r = cli(capsys, "render", run_dir, "--stride", "1e-9", "--out", tmp_path / "frames")
    assert r.code == 2 and "more than 10000 frames" in r.err
    assert not list((tmp_path / "frames").glob("*.png")) if (tmp_path / "frames").exists() else True


def _batch(capsys, mission, out, *more):
    return cli(capsys, "batch", mission, "--out", out, "--no-plots", "--quiet", "--jobs", "1", *more)


def test_a_hand_edited_run_json_is_run_again(tmp_path, capsys):
    # Defect 18: "wall_time": "abc" was a ValueError.
    mission, out = write_mission(tmp_path), tmp_path / "b"
    assert _batch(capsys, mission, out).code == 0
    record = out / "tiny" / "default" / "run.json"
    data = json.loads(record.read_text())
    data["wall_time"] = "abc"
    record.write_text(json.dumps(data))
    r = cli(capsys, "batch", mission, "--out", out, "--no-plots", "--jobs", "1")
    assert r.code == 0 and "1 runs (0 reused): 1 ok" in r.out, r.out + r.err
    assert isinstance(json.loads(record.read_text())["wall_time"], float)


def test_a_results_csv_folder_is_refused_before_any_run(tmp_path, capsys):
    mission, out = write_mission(tmp_path), tmp_path / "b"
    (out / "results.csv").mkdir(parents=True)
    r = _batch(capsys, mission, out)
    assert r.code == 2 and "results.csv: error: is not a file" in r.err
    assert not (out / "tiny").exists()
    _no_traceback(r)


def test_a_full_disk_ends_like_an_interrupt(tmp_path):
    # Defect 20. A file-size limit makes the kernel fail the write (EFBIG; Python ignores
    # SIGXFSZ) where a full disk would fail it with ENOSPC: the same path through the writer.
    mission = write_mission(tmp_path, text=TINY.replace("duration 1s", "duration 1000s"))
    out = tmp_path / "o"
    limit = 64 * 1024

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = subprocess.run(
        [sys.executable, "-m", "fctl", "run", str(mission), "--out", str(out), "--no-plots", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=small_files,
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "the run stopped early: cannot write trajectory.csv: File too large" in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "File too large" in summary["stopped"]
    text = (out / "trajectory.csv").read_text()
    assert text.endswith("\n")
    rows = text.splitlines()[1:]
    assert rows and len(rows) % 2 == 0  # whole ticks of the two robots
    assert all(len(r.split(",")) == 18 for r in rows)
    assert not list(out.glob("*.part"))


def test_check_of_a_fifo_does_not_block(tmp_path, capsys):
    # Defect 21.
    fifo = tmp_path / "pipe.mission"
    os.mkfifo(fifo)
    r = cli(capsys, "check", fifo)
    assert r.code == 2 and f"{fifo}: error: cannot read the mission: not a regular file" in r.err


@pytest.mark.parametrize(
    ("value", "words"),
    [
        ("-1", "timeout: must be a positive number of seconds"),
        ("0", "timeout: must be a positive number of seconds"),
        # --timeout reads a time with its unit (issue 22, item 20): not a number at all there.
        ("nan", "argument --timeout: expected a number with an optional unit"),
        ("inf", "argument --timeout: expected a number with an optional unit"),
    ],
)
def test_timeouts_that_mean_nothing_are_refused(tmp_path, capsys, value, words):
    r = _batch(capsys, write_mission(tmp_path), tmp_path / "b", "--timeout", value)
    assert r.code == 2 and words in r.err
    assert not (tmp_path / "b" / "tiny").exists()


@pytest.mark.parametrize("seed", ["1000000001", "4294967295"])
def test_seeds_up_to_2_32_minus_1_are_taken(tmp_path, capsys, seed):
    out = tmp_path / "o"
    r = cli(capsys, "run", write_mission(tmp_path), "--seed", seed, "--out", out, "--no-plots", "--quiet")
    assert r.code == 0, r.err
    assert json.loads((out / "summary.json").read_text())["seed"] == int(seed)
    r = cli(capsys, "run", write_mission(tmp_path), "--seed", "4294967296", "--out", out, "--no-plots")
    # The option itself refuses it, with the rule every seed follows (fctl/seeds.py).
    assert r.code == 2 and "argument --seed: a seed is a whole number from 0 to 2^32 - 1" in r.err


@pytest.mark.parametrize(
    ("more", "words"),
    [
        (["--seeds", "0..100000000000"], "seeds are more than a batch's 100000 runs"),
        (["--set", "serial.k=" + ",".join(str(i + 1) for i in range(60)), "--set", "serial.d0=" + ",".join(f"0.{i + 1}" for i in range(9)), "--seeds", "0..199"], "over the limit of 100000"),
        (["--set", "serial.k=" + ",".join(str(i + 1) for i in range(1001))], "1001 values are more than 1000"),
    ],
    ids=["seeds", "product", "axis"],
)
def test_batch_planning_is_capped(tmp_path, capsys, more, words):
    # Defect 22: MemoryError.
    r = _batch(capsys, write_mission(tmp_path), tmp_path / "b", *more)
    assert r.code == 2 and words in r.err
    assert not (tmp_path / "b").exists()
    _no_traceback(r)


HUGE = "team 1000 column\nduration 1000000s\nrates control=100000Hz log=100000Hz\nserial\n"


def test_the_expected_output_size_is_stated_and_bounded(tmp_path, capsys):
    # Defect 23: about 1e15 rows checked clean.
    mission = write_mission(tmp_path, "huge.mission", HUGE)
    r = cli(capsys, "check", mission)
    assert r.code == 0
    assert "note: expected output: trajectory.csv about 24.0 PB (100,000,000,001,000 rows)" in r.out
    assert "--allow-large-output" in r.out
    refused = cli(capsys, "run", mission, "--out", tmp_path / "o")
    assert refused.code == 2 and "over the limit of 10.0 GB" in refused.err
    assert not (tmp_path / "o").exists()
    tiny = cli(capsys, "run", write_mission(tmp_path), "--out", tmp_path / "t", "--no-plots")
    assert tiny.code == 0 and "expected output: trajectory.csv about" in tiny.out
