"""Issue 13, defects 7-12: results that say what ran, reuse that notices every change, no
vacuous pass, bounded worlds, no stale figures, and silent drops flagged."""

from __future__ import annotations

import csv
import json

import pytest
from cli_support import TINY, cli, write_mission


@pytest.mark.parametrize(
    ("sweep", "option"),
    [("duration=1,2", ["--duration", "3"]), ("dynamics=kinematic,physics", ["--dynamics", "kinematic"])],
    ids=["duration", "dynamics"],
)
def test_a_swept_option_and_the_option_together_are_a_usage_error(tmp_path, capsys, sweep, option):
    # Defect 7: both runs ran at --duration while results.csv listed the swept values.
    mission = write_mission(tmp_path)
    out = tmp_path / "out"
    r = cli(capsys, "batch", mission, "--set", sweep, *option, "--out", out, "--no-plots", "--quiet")
    assert r.code == 2
    name = sweep.split("=")[0]
    assert f"--set {name}: conflicts with --{name}" in r.err
    assert not (out / "tiny").exists()


def test_run_refuses_set_and_option_for_one_setting(tmp_path, capsys):
    r = cli(capsys, "run", write_mission(tmp_path), "--set", "duration=2", "--duration", "1", "--out", tmp_path / "o")
    assert r.code == 2 and "--set duration: conflicts with --duration" in r.err


def test_a_swept_duration_alone_runs_each_value(tmp_path, capsys):
    out = tmp_path / "out"
    r = cli(capsys, "batch", write_mission(tmp_path), "--set", "duration=1,2", "--out", out, "--no-plots", "--quiet", "--jobs", "1")
    assert r.code == 0, r.err
    rows = list(csv.DictReader((out / "results.csv").open()))
    for row in rows:
        summary = json.loads((out / row["run_id"] / "summary.json").read_text())
        assert float(row["duration"]) == summary["simulated_time"] == summary["duration"]


def test_a_world_edit_is_not_hidden_by_reuse(tmp_path, capsys):
    # Defect 8: reuse compared the mission's hash only.
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "room.yaml").write_text("name: room\nground: true\n")
    mission = write_mission(folder, text=TINY.replace("world empty", 'world "room.yaml"'))
    out = tmp_path / "out"
    args = ("batch", mission, "--seeds", "0,1", "--out", out, "--no-plots", "--jobs", "1")
    first = cli(capsys, *args)
    assert first.code == 0 and "2 runs (0 reused): 2 ok" in first.out, first.out
    again = cli(capsys, *args)
    assert "2 runs (2 reused): 2 ok" in again.out
    # A box on the follower's start: every run now fails at its start check.
    (folder / "room.yaml").write_text(
        "name: room\nground: true\nboxes:\n  - {center: [-0.8, 0.0], size: [0.4, 0.4, 0.5]}\n"
    )
    edited = cli(capsys, *args)
    assert edited.code == 1
    assert "2 runs (0 reused): 0 ok" in edited.out and "2 failed" in edited.out, edited.out
    assert "starts inside an obstacle" in edited.err


def test_reuse_needs_the_same_software(tmp_path, capsys):
    out = tmp_path / "out"
    args = ("batch", write_mission(tmp_path), "--out", out, "--no-plots", "--jobs", "1", "--quiet")
    assert cli(capsys, *args).code == 0
    record = out / "tiny" / "default" / "run.json"
    data = json.loads(record.read_text())
    data["versions"]["fctl_source"] = "another checkout"
    record.write_text(json.dumps(data))
    stamp = (out / "tiny" / "default" / "trajectory.csv").stat().st_mtime_ns
    assert cli(capsys, *args).code == 0
    assert (out / "tiny" / "default" / "trajectory.csv").stat().st_mtime_ns != stamp


@pytest.mark.parametrize(
    ("expect", "words"),
    [("min obstacle distance < 1.6", "no obstacle"), ("min obstacle distance > 2", "no obstacle")],
    ids=["below-range", "above-range"],
)
def test_obstacle_distance_in_an_empty_world_is_vacuous(tmp_path, capsys, expect, words):
    # Defect 9: both used to be judged against the sensor's 1.5 m range (one passed).
    mission = write_mission(tmp_path, text=TINY + f"expect {expect}\n")
    r = cli(capsys, "run", mission, "--out", tmp_path / "o", "--no-plots")
    assert r.code == 1
    assert "vacuous" in r.err and words in r.err


def test_robot_distance_with_one_robot_is_vacuous(tmp_path, capsys):
    text = TINY.replace("team 2 column spacing=0.8", "team 1") + "expect min distance > 1000\n"
    r = cli(capsys, "run", write_mission(tmp_path, text=text), "--out", tmp_path / "o", "--no-plots")
    assert r.code == 1 and "vacuous: fewer than two robots" in r.err


@pytest.mark.parametrize("size", ["1.0e+300", "2.0e+9"], ids=["overflow", "above-1e9"])
def test_world_numbers_beyond_1e9_are_refused(tmp_path, capsys, size):
    # Defect 10: a 1e300 m box passed the start check and its distances were NaN.
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "big.yaml").write_text(
        f"name: big\nboxes:\n  - {{center: [0.0, 50.0], size: [{size}, 1.0, 1.0]}}\n"
    )
    mission = write_mission(folder, text=TINY.replace("world empty", 'world "big.yaml"'))
    r = cli(capsys, "check", mission)
    assert r.code == 2
    assert "big.yaml: boxes[0].size[0]" in r.err and ("out of range" in r.err or "finite" in r.err)


def test_a_no_plots_rerun_leaves_no_old_figures(tmp_path, capsys):
    # Defect 11: the previous run's PNGs stayed beside the new data.
    mission = write_mission(tmp_path)
    out = tmp_path / "o"
    assert cli(capsys, "run", mission, "--out", out, "--quiet").code == 0
    assert (out / "trajectory.png").is_file()
    assert cli(capsys, "run", mission, "--out", out, "--quiet", "--no-plots").code == 0
    assert not list(out.glob("*.png")) and (out / "summary.json").is_file()


def test_an_interrupt_while_drawing_leaves_no_partial_figures(tmp_path, capsys, monkeypatch):
    # Defect 11: exit 1 with only some figures written. The interrupt is raised when the
    # second figure is saved, as a Ctrl-C at that moment would.
    from fctl.plot import figure

    real = figure.save_figure
    calls = []

    def interrupted(fig, out_dir, name, formats):
        calls.append(name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(fig, out_dir, name, formats)

    monkeypatch.setattr("fctl.plot.draw.save_figure", interrupted)
    out = tmp_path / "o"
    r = cli(capsys, "run", write_mission(tmp_path), "--out", out, "--quiet")
    assert r.code == 1
    assert "drawing the figures failed (interrupted)" in r.err and f"fctl plot {out}" in r.err
    assert calls[:1] == ["trajectory"]
    assert not list(out.glob("*.png")) and not list(out.glob("*.part"))
    assert json.loads((out / "summary.json").read_text())["complete"] is True


def test_duplicate_yaml_keys_are_an_error(tmp_path, capsys):
    # Defect 12: the second 'boxes' silently replaced the first.
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "dup.yaml").write_text(
        "name: dup\nboxes:\n  - {center: [5, 5], size: [1, 1, 1]}\nboxes:\n  - {center: [9, 9], size: [1, 1, 1]}\n"
    )
    r = cli(capsys, "check", write_mission(folder, text=TINY.replace("world empty", 'world "dup.yaml"')))
    assert r.code == 2
    assert "dup.yaml" in r.err and "'boxes' is given twice (first at line 2)" in r.err and "line 4" in r.err


def test_a_leader_value_given_twice_is_an_error(tmp_path, capsys):
    text = TINY.replace("leader v=0.1 omega=0", "leader at 0s v=0.2\nleader v=0.3")
    r = cli(capsys, "check", write_mission(tmp_path, text=text))
    assert r.code == 2
    assert "tiny.mission:5:14: error: the leader's v at 0 s is given twice" in r.err


def test_a_zero_dwell_pair_of_time_guards_is_flagged(tmp_path, capsys):
    text = TINY.replace(
        "serial d0=0.8 k=0.5",
        "mode a: serial d0=0.8\nmode b: serial d0=1\na -> b when time >= 0s\nb -> a when time >= 0s",
    )
    r = cli(capsys, "check", write_mission(tmp_path, text=text))
    assert r.code == 0
    assert "warning: 'a' and 'b' can switch back and forth on every tick" in r.out


def test_the_default_line_with_serial_is_warned_about(tmp_path, capsys):
    r = cli(capsys, "check", write_mission(tmp_path, text="team 4 line\nserial\n"))
    assert r.code == 0
    assert "warning: robots 2, 3, 4 start abreast of their targets" in r.out
    column = cli(capsys, "check", write_mission(tmp_path, "col.mission", "team 4 column\nserial\n"))
    assert "abreast" not in column.out
