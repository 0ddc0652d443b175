"""Broken and hostile world files reached through a mission: exit 2 with the file and key."""

from __future__ import annotations

import pytest

from fctl.cli import main

BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True)
)

WORLDS = {
    "alias-bomb": (BOMB, "fuzz.yaml"),
    "wrong-type": ("name: w\nwalls: 3\n", "walls"),
    "nan-size": ("name: w\nboxes:\n  - {center: [1, 1], size: [.nan, 1, 1]}\n", "boxes[0].size"),
    "negative": ("name: w\ncylinders:\n  - {center: [1, 1], radius: -1}\n", "cylinders[0].radius"),
    "unknown-key": ("name: w\nwals: []\n", "did you mean walls?"),
    "not-yaml": ("name: [unclosed\n", "fuzz.yaml"),
    "python-tag": ("name: !!python/object/apply:os.system ['echo pwned']\n", "fuzz.yaml"),
    "degenerate-polygon": ("name: w\npolygons:\n  - {points: [[0,0],[1,0]], height: 1}\n", "polygons[0]"),
}


@pytest.mark.parametrize("key", sorted(WORLDS), ids=sorted(WORLDS))
@pytest.mark.parametrize("command", ["check", "run"])
def test_bad_world_is_refused_with_file_and_key(tmp_path, capsys, key, command):
    text, needle = WORLDS[key]
    (tmp_path / "fuzz.yaml").write_text(text)
    mission = tmp_path / "m.mission"
    mission.write_text("world \"fuzz.yaml\"\nteam 2 column\nserial\n")
    args = [command, str(mission)]
    if command == "run":
        args += ["--no-plots", "--quiet", "--out", str(tmp_path / "out")]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    assert needle in err, err
    assert not (tmp_path / "pwned").exists()
    assert not (tmp_path / "out" / "trajectory.csv").exists()


def test_robot_inside_an_obstacle_is_refused(tmp_path, capsys):
    (tmp_path / "w.yaml").write_text("name: w\nboxes:\n  - {center: [0, 0], size: [1, 1, 0.5]}\n")
    mission = tmp_path / "m.mission"
    mission.write_text("world \"w.yaml\"\nteam 2 at (0, 0, 0), (-3, 0, 0)\nserial\n")
    code = main(["check", str(mission)])
    err = capsys.readouterr().err
    assert code == 2 and "m.mission:" in err and "inside" in err, err
