"""Round three (issue 22) of `fctl check` and the command line: Zeno self-loops, starts outside
the world, vacuous expectations, units on options, out-of-range --set values, a missing `then`,
and the avoidance band that stops chattering at the obstacle sensor's range."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
from cli_support import TINY, cli, write_mission

ROOT = Path(__file__).resolve().parents[2]


def test_a_self_loop_that_fires_every_tick_is_a_zeno_warning(tmp_path, capsys):
    text = TINY.replace("serial d0=0.8 k=0.5\n", "mode a: serial d0=0.8 k=0.5\na -> a when time >= 0s\n")
    r = cli(capsys, "check", write_mission(tmp_path, text=text))
    assert r.code == 0, r.err
    assert "tiny.mission:8:1: warning: 'a -> a' fires on every tick while its guard holds (Zeno)" in r.out
    # A loop that must wait in its mode first fires every T at most, as does one out of a mode with a dwell.
    for calm in ("a -> a when time >= 0s and in mode for 1s", "a -> a when time >= 0s\nswitching dwell=0.5s"):
        quiet = cli(capsys, "check", write_mission(tmp_path, text=text.replace("a -> a when time >= 0s", calm)))
        assert quiet.code == 0 and "Zeno" not in quiet.out, quiet.out + quiet.err


def test_starts_outside_the_world_are_flagged_and_the_shipped_platoons_fit_their_world(tmp_path, capsys):
    outside = TINY.replace("team 2 column spacing=0.8", "team 2 column spacing=0.8 origin=(30, 0)")
    r = cli(capsys, "check", write_mission(tmp_path, text=outside))
    assert r.code == 0, r.err
    assert (
        "tiny.mission:4:1: warning: 2 of 2 robots start outside the world's bounds (x -4..20, y -5..3)"
        in r.out
    ), r.out
    # missions/examples/thousand_platoons started 983 of its 1000 robots (83 of 100) outside.
    mission = ROOT / "missions" / "examples" / "thousand_platoons.mission"
    for count in ("100", "1000"):
        shipped = cli(capsys, "check", mission, "--set", f"team.count={count}")
        assert shipped.code == 0 and "outside the world's bounds" not in shipped.out, shipped.out
    out = tmp_path / "platoons"
    run = cli(capsys, "run", mission, "--set", "team.count=100", "--duration", "1s", "--out", out, "--no-plots", "--quiet")
    assert run.code == 0, run.err
    assert json.loads((out / "summary.json").read_text())["out_of_bounds"] == 0


def test_an_obstacle_distance_expectation_without_obstacles_is_flagged_at_check(tmp_path, capsys):
    text = TINY + "expect min obstacle distance > 0.1\n"
    r = cli(capsys, "check", write_mission(tmp_path, text=text))
    assert r.code == 0, r.err
    assert "tiny.mission:8:1: warning: world 'empty' has no obstacles: 'expect min obstacle distance'" in r.out


def test_time_and_length_options_take_units(tmp_path, capsys):
    mission = write_mission(tmp_path)
    for given, seconds in (("2s", 2.0), ("0.05min", 3.0), ("1500ms", 1.5), ("2", 2.0)):
        out = tmp_path / f"run-{given}"
        r = cli(capsys, "run", mission, "--duration", given, "--out", out, "--no-plots", "--quiet")
        assert r.code == 0, r.err
        assert json.loads((out / "summary.json").read_text())["duration"] == seconds
    refused = cli(capsys, "run", mission, "--duration", "2m", "--out", tmp_path / "bad", "--no-plots")
    assert refused.code == 2  # argparse's own exit status
    assert "argument --duration: '2m' is a time (s, ms, min, h), not a length" in refused.err
    assert not (tmp_path / "bad").exists()
    batch = cli(
        capsys, "batch", mission, "--duration", "500ms", "--timeout", "2min", "--window-after", "0.2s",
        "--settle-tolerance", "5cm", "--out", tmp_path / "batch", "--no-plots", "--quiet", "--jobs", "1",
    )  # fmt: skip
    assert batch.code == 0, batch.err
    assert (tmp_path / "batch" / "results.csv").is_file()


@pytest.mark.parametrize(("key", "label"), [("k", "serial k"), ("d0", "serial d0")], ids=["k", "d0"])
def test_a_set_value_beyond_1e9_is_a_located_error_naming_the_parameter(tmp_path, capsys, key, label):
    mission = write_mission(tmp_path)
    r = cli(capsys, "check", mission, "--set", f"{key}=1e300")
    assert r.code == 2
    assert "tiny.mission:7:" in r.err and f"error: {label} is out of range, got 1e+300 (from --set {key}=1e300)" in r.err
    assert "within ±1e+09" in r.err and "seed" not in r.err


def test_a_missing_then_between_phases_is_named(tmp_path, capsys):
    text = TINY.replace("serial d0=0.8 k=0.5\n", "parallel d0=0.8 for 25s serial d0=0.8\n")
    r = cli(capsys, "check", write_mission(tmp_path, text=text))
    assert r.code == 2
    assert "tiny.mission:7:25: error: a phase ends at its exit: 'then' is missing before 'serial'" in r.err
    assert "start the next phase with 'then serial ...'" in r.err


# A lone leader with `leader avoids` driving at a long wall at 50 degrees; the obstacle sensor
# 0.095 m ahead of the centre (robots/diffdrive.yaml), 1 m range all round.
AT_THE_WALL = """\
world long_wall
dynamics kinematic
team 1 line origin=(0, 2) heading=-50deg
leader v=0.1 omega=0
leader avoids
obstacle rays=72 fov=355deg range=1
duration 60s
avoid k1=0.1 k2=0.5{band}
"""


def _avoidance_entries(run: Path) -> tuple[int, float]:
    """How often the wall came into the sensor's 1 m range, and the final heading (degrees)."""
    with open(run / "trajectory.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    seen = [float(row["obstacle"]) < 1.0 for row in rows]
    entries = sum(1 for before, now in zip([False, *seen], seen, strict=False) if now and not before)
    return entries, math.degrees(float(rows[-1]["theta"]))


def test_avoid_band_stops_chattering_at_the_range_edge(tmp_path, capsys):
    runs = {}
    for band in ("", " band=5cm"):
        mission = write_mission(tmp_path / f"m{len(band)}", "wall.mission", AT_THE_WALL.format(band=band))
        out = tmp_path / f"run{len(band)}"
        r = cli(capsys, "run", mission, "--out", out, "--no-plots", "--quiet")
        assert r.code == 0, r.err
        runs[band] = _avoidance_entries(out)
    chatter, calm = runs[""], runs[" band=5cm"]
    # Without a band: in and out along the range's edge, ending parallel to the wall.
    assert chatter[0] >= 10 and abs(chatter[1]) < 2.0, chatter
    # With it: one entry, and the robot leaves heading away from the wall.
    assert calm[0] == 1 and calm[1] > 4.0, calm
    # summary.json lists the band only where a mission sets one: the records of runs made
    # before the band existed (band 0) stay byte-identical.
    listed = {}
    for band in ("", " band=5cm"):
        summary = json.loads((tmp_path / f"run{len(band)}" / "summary.json").read_text())
        listed[band] = summary["parameters"]["automaton"]["modes"]
    assert all("band" not in m["avoid"] for m in listed[""].values()), listed[""]
    assert [m["avoid"]["band"] for m in listed[" band=5cm"].values()] == [0.05], listed
