"""Issue 10 item 7 through ``fctl check``: siblings on one spot, set-points the neighbour sensor
cannot see, a leader above the robot's limits, sensor ranges far beyond the world. Warnings
with a location (exit 0); a mission without these slips gets none of them."""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.cli import main

NAIVE_V = (
    "mission naive_v\n"
    "team at (0, 0), (-0.7, 0.5), (-0.7, -0.5), (-1.4, 1), (-1.4, -1)\n"
    "follows 2 -> 1, 3 -> 1, 4 -> 2, 5 -> 3\n"
    "duration 20s\n"
    "serial d0=0.8 beta0=35deg\n"
)


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> tuple[int, str, Path]:
    path = tmp_path / "m.mission"
    path.write_text(text)
    code = main(["check", str(path)])
    captured = capsys.readouterr()
    return code, captured.out + captured.err, path


def _warnings(out: str) -> list[str]:
    return [line for line in out.splitlines() if ": warning: " in line]


def test_the_naive_v_of_five_is_warned_at_the_sibling_link(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, path = _check(tmp_path, capsys, NAIVE_V)
    assert code == 0, out
    assert _warnings(out) == [
        f"{path}:3:17: warning: robots 2 and 3 both follow robot 1 at one set-point "
        "(serial d0=0.8 m beta0=35deg): they converge onto one spot (give siblings their own "
        "set-points on their links ('follows 2 -> 1 beta0=-35deg, 3 -> 1 beta0=35deg'), or write "
        "'follows ... shared=on' if they are meant to meet)"
    ]


def test_siblings_meant_to_share_a_spot_say_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = NAIVE_V.replace("5 -> 3\n", "5 -> 3 shared=on\n")
    code, out, _ = _check(tmp_path, capsys, text)
    assert code == 0, out
    assert _warnings(out) == []
    main(["fmt", str(tmp_path / "m.mission")])
    capsys.readouterr()
    assert "follows 2 -> 1, 3 -> 1, 4 -> 2, 5 -> 3 shared=on\n" in (tmp_path / "m.mission").read_text()


def test_siblings_that_may_choose_different_modes_are_not_warned(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The V of missions/examples/v_formation_tree: each robot picks its wing by where it starts.
    text = NAIVE_V.replace(
        "serial d0=0.8 beta0=35deg\n",
        "mode boot: serial d0=0.8 beta0=-35deg\n"
        "mode left: serial d0=0.8 beta0=-35deg final\n"
        "mode right: serial d0=0.8 beta0=35deg final\n"
        "boot -> left when converged within 0.3\n"
        "boot -> right when not converged within 0.3\n",
    )
    code, out, _ = _check(tmp_path, capsys, text)
    assert code == 0, out
    assert not [w for w in _warnings(out) if "one spot" in w]


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ("serial d0=80", "1:8", "serial d0=80 m is beyond the neighbour sensor's range (3 m)"),
        ("neighbour fov=120deg\nserial beta0=70deg", "2:8", "serial beta0=70deg lies outside the neighbour sensor's field of view (120deg)"),
        ("neighbour range=1\nparallel d0=1.2", "2:10", "parallel d0=1.2 m is beyond the neighbour sensor's range (1 m)"),
        ("leader v=10\nserial", "1:8", "the leader's v reaches 10 m/s, above the robot's v_max=0.5 m/s"),
        ("leader at 5s omega=8\nserial", "1:14", "the leader's omega reaches 8 rad/s, above the robot's omega_max=4 rad/s"),
        ("limits v_max=0.2\nleader v=0.3\nserial", "2:8", "the leader's v reaches 0.3 m/s, above the robot's v_max=0.2 m/s"),
        ("leader omega=5*sin(0.1*t)\nserial", "1:14", "the leader's omega reaches 5 rad/s at t=15.7 s, above the robot's omega_max=4 rad/s"),
        ("leader waypoints (5, 0) speed=2\nserial", "1:25", "the leader's v reaches 2 m/s, above the robot's v_max=0.5 m/s"),
        ("world passage\nobstacle range=300\nserial", "2:10", "obstacle range=300 m is far beyond the world (23.5 m x 12 m)"),
    ],
    ids=["d0-beyond-range", "beta0-outside-fov", "parallel-beyond-range", "leader-v", "leader-at-omega",
         "mission-limits", "time-function", "waypoint-speed", "obstacle-range"],
)
def test_unit_slips_are_warned_with_a_location(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, where: str, message: str
) -> None:
    code, out, path = _check(tmp_path, capsys, text + "\nteam 2 column\n")
    assert code == 0, out
    assert any(w.startswith(f"{path}:{where}: warning: {message}") for w in _warnings(out)), out


def test_a_mission_within_its_limits_gets_no_such_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (
        "world passage\nteam 3 column origin=(0.5, 0)\nleader v=0.5 omega=if(t < 5s, 0, -4)\n"
        "neighbour range=3 fov=240deg\nobstacle range=1.5\nserial d0=3 beta0=-89deg\n"
    )
    code, out, _ = _check(tmp_path, capsys, text)
    assert code == 0, out
    assert _warnings(out) == [], out
