"""Issue 10 item 1 through ``fctl run``: the V of five holds each follower at its own link's
set-point, robot 3's sensor outage loses robot 3's target only in its window, and a mixed team
saturates each robot at its own profile's limits, in kinematic and physics dynamics."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "missions" / "examples"


def _run(tmp_path: Path, name: str, dynamics: str, capsys: pytest.CaptureFixture[str]) -> Path:
    out = tmp_path / f"{name}-{dynamics}"
    code = main(["run", str(EXAMPLES / f"{name}.mission"), "--no-plots", "--dynamics", dynamics, "--out", str(out)])
    text = capsys.readouterr()
    assert code == 0, text.out + text.err
    return out


def _rows(run: Path) -> list[dict[str, str]]:
    with (run / "trajectory.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_each_follower_of_the_v_sits_at_its_own_link_set_point(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = _rows(_run(tmp_path, "v_of_five", dynamics, capsys))
    end = rows[-1]["t"]
    last = {int(r["robot"]): r for r in rows if r["t"] == end}
    # The links of missions/examples/v_of_five.mission: (d0, beta0) of robots 2..5.
    wanted = {2: (0.8, -35.0), 3: (0.8, 35.0), 4: (1.0, -35.0), 5: (1.0, 35.0)}
    for robot, (d0, beta0) in wanted.items():
        r = last[robot]
        assert float(r["d0"]) == pytest.approx(d0) and math.degrees(float(r["beta0"])) == pytest.approx(beta0)
        assert abs(float(r["d"]) - d0) < 1e-3, (robot, r["d"])
        assert abs(math.degrees(float(r["beta"])) - beta0) < 0.1, (robot, r["beta"])
    lines = (tmp_path / f"v_of_five-{dynamics}" / "events.jsonl").read_text().splitlines()
    assert not [e for e in map(json.loads, lines) if e.get("kind") == "collision"]


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_only_robot_3_loses_its_target_and_only_in_its_outage(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _run(tmp_path, "sensor_outage", dynamics, capsys)
    events = [json.loads(line) for line in (run / "events.jsonl").read_text().splitlines()]
    lost = [e for e in events if e.get("kind") == "target_lost"]
    found = [e for e in events if e.get("kind") == "target_found"]
    assert [(e["robot"], e["t"]) for e in lost] == [(3, pytest.approx(15.0))]
    assert [(e["robot"], e["t"]) for e in found] == [(3, pytest.approx(25.0))]
    rows = _rows(run)
    flagged = {(int(r["robot"]), float(r["t"])) for r in rows if r["lost"] in ("1", "True", "true")}
    assert flagged and {robot for robot, _ in flagged} == {3}
    assert all(15.0 <= t < 25.0 for _, t in flagged)


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_a_mixed_team_saturates_each_robot_at_its_own_limits(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = _rows(_run(tmp_path, "mixed_team", dynamics, capsys))
    top = {i: max(abs(float(r["v"])) for r in rows if int(r["robot"]) == i) for i in (1, 2, 3, 4)}
    # v is the commanded (saturated) speed: diffdrive's v_max = 0.5 for R2, small's 0.4 for R3,
    # the robot's own limits v_max=0.3 for R4 (a small robot).
    assert 0.49 < top[2] <= 0.5 + 1e-12
    assert 0.39 < top[3] <= 0.4 + 1e-12
    assert 0.29 < top[4] <= 0.3 + 1e-12


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_a_mixed_team_records_and_draws_each_robot_with_its_own_body(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from matplotlib.collections import PolyCollection

    from fctl.plot.trajectory import plot_trajectory
    from fctl.results import load_run

    run_dir = _run(tmp_path, "mixed_team", dynamics, capsys)
    scene = json.loads((run_dir / "scene.json").read_text())
    own = scene["robot_profiles"]
    assert [p["name"] for p in own] == ["diffdrive", "diffdrive", "small", "small"]
    assert [p["radius"] for p in own] == [0.128, 0.128, 0.085, 0.085]
    assert own[3]["v_max"] == 0.3 and own[2]["v_max"] == 0.4
    assert [p["obstacle_mount"]["x"] for p in own] == [0.095, 0.095, 0.065, 0.065]
    assert scene["robot"]["name"] == "diffdrive"  # the team's, as older readers expect
    run = load_run(run_dir)
    assert run.robot_radii.tolist() == [0.128, 0.128, 0.085, 0.085]
    assert run.mount_offsets("neighbour").tolist() == [0.0, 0.0, 0.02, 0.02]
    # The drawn footprint rings have each robot's own radius.
    fig = plot_trajectory(run)
    rings = [c for c in fig.axes[0].collections if isinstance(c, PolyCollection) and c.get_facecolor().size == 0]
    last = rings[-1].get_paths()
    sizes = [float(np.ptp(path.vertices[:-1, 0])) / 2 for path in last]
    np.testing.assert_allclose(sizes, [0.128, 0.128, 0.085, 0.085], rtol=1e-3)
    # fctl view's page data gives each robot's size and mounts; a one-profile run's has none.
    from fctl.view.page import view_data

    page = view_data(run)
    assert page["radii"] == [0.128, 0.128, 0.085, 0.085] and page["radius"] == 0.128
    assert page["sensors"]["obstacle"]["mounts"] == [0.095, 0.095, 0.065, 0.065]
    # fctl plot redraws every figure of the run, the sensor footprints included.
    code = main(["plot", str(run_dir), "--out", str(tmp_path / "figs"), "--footprint", "20"])
    text = capsys.readouterr()
    assert code == 0, text.out + text.err
    assert (tmp_path / "figs" / "trajectory.png").stat().st_size > 0


def test_a_run_without_per_robot_profiles_draws_every_robot_with_the_team_radius(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = _run(tmp_path, "v_of_five", "kinematic", capsys)
    scene = json.loads((run_dir / "scene.json").read_text())
    assert "robot_profiles" not in scene  # a one-profile team's scene.json is as before
    from fctl.results import load_run

    run = load_run(run_dir)
    assert not run.mixed_team and run.robot_radii.tolist() == [0.128] * 5
    from fctl.view.page import view_data

    assert "radii" not in view_data(run)


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> tuple[int, str, Path]:
    path = tmp_path / "m.mission"
    path.write_text(text)
    code = main(["check", str(path)])
    out = capsys.readouterr()
    return code, out.out + out.err, path


TWO = "mission pair\nrobot diffdrive\nworld empty\nserial d0=0.8\n"


@pytest.mark.parametrize(
    ("profile", "gap", "overlap"),
    [("diffdrive", 0.23, True), ("small", 0.23, False), ("small", 0.2, True)],
    ids=["two-big", "big-and-small", "big-and-small-too-close"],
)
def test_start_overlaps_use_each_robots_own_radius(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], profile: str, gap: float, overlap: bool
) -> None:
    # diffdrive's radius is 0.128 m, small's 0.085 m: 0.23 m apart only two diffdrives overlap.
    text = TWO + f"team at (0, 0), (-{gap}, 0)\nrobot 2: profile {profile}\n"
    code, out, path = _check(tmp_path, capsys, text)
    assert "Traceback" not in out
    if overlap:
        need = 0.256 if profile == "diffdrive" else 0.213
        assert code == 2, out
        assert f"{path}:5:17: error: robots 1 and 2 overlap at their start: {gap:g} m apart, they need {need:g} m" in out
    else:
        assert code == 0, out


@pytest.mark.parametrize(("profile", "ok"), [("diffdrive", False), ("small", True)])
def test_obstacle_clearance_at_the_start_uses_the_robots_own_radius(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], profile: str, ok: bool
) -> None:
    # Robot 2 starts 0.1 m from the face of worlds/wall.yaml's wall (from (1, -3.25) to
    # (14.5, -2.45), 0.1 m thick): more than the small robot's radius, less than diffdrive's.
    a = math.atan2(0.8, 13.5)
    along = 9.0 / math.cos(a)  # 9 m along the wall from its start
    normal = (-math.sin(a), math.cos(a))
    x = 1.0 + along * math.cos(a) + (0.05 + 0.1) * normal[0]
    y = -3.25 + along * math.sin(a) + (0.05 + 0.1) * normal[1]
    text = TWO.replace("world empty", "world wall") + f"team at (0, 0), ({x:.6f}, {y:.6f})\nrobot 2: profile {profile}\n"
    code, out, path = _check(tmp_path, capsys, text)
    assert "Traceback" not in out
    if ok:
        assert code == 0, out
    else:
        assert code == 2, out
        assert f"{path}:5:17: error: robot 2 starts 0.1 m from an obstacle at ({x:.6g}, {y:.6g}); its radius is 0.128 m" in out


def test_summary_lists_each_robots_own_settings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mixed = json.loads((_run(tmp_path, "mixed_team", "kinematic", capsys) / "summary.json").read_text())
    own = mixed["per_robot"]
    assert [own[k]["profile"]["name"] for k in "1234"] == ["diffdrive", "diffdrive", "small", "small"]
    assert [own[k]["profile"]["radius"] for k in "1234"] == [0.128, 0.128, 0.085, 0.085]
    assert [own[k]["profile"]["v_max"] for k in "1234"] == [0.5, 0.5, 0.4, 0.3]
    outage = json.loads((_run(tmp_path, "sensor_outage", "kinematic", capsys) / "summary.json").read_text())
    assert outage["per_robot"] == {"3": {"neighbour": {"faults": {"outage": [15.0, 25.0]}}}}
    v = json.loads((_run(tmp_path, "v_of_five", "kinematic", capsys) / "summary.json").read_text())
    assert v["per_robot"]["5"]["params"] == {"serial.d0": 1.0, "serial.beta0": pytest.approx(math.radians(35))}
    assert "per_robot" not in json.loads(
        (_run(tmp_path, "neighbour_dropout", "kinematic", capsys) / "summary.json").read_text()
    )


def test_a_render_rebuilds_each_robot_of_a_mixed_team_from_its_own_urdf(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import pybullet as p

    from fctl.render.scene import RenderScene
    from fctl.results import load_run

    run = load_run(_run(tmp_path, "mixed_team", "kinematic", capsys))
    with RenderScene(run) as scene:
        names = [p.getBodyInfo(b, physicsClientId=scene.client)[1].decode() for b in scene.scene.robots]
    assert names == ["fctl_diffdrive_kinematic"] * 2 + ["fctl_small_kinematic"] * 2


@pytest.mark.parametrize(
    ("extra", "limit"),
    [("", None), ("robot 1: profile small\n", "0.4"), ("robots 1, 2: profile small\nrobot 1: limits v_max=0.3\n", "0.3")],
    ids=["team", "own-profile", "own-limits"],
)
def test_the_leaders_reference_is_checked_against_its_own_limits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: str, limit: str | None
) -> None:
    code, out, path = _check(tmp_path, capsys, TWO + "team 3 column\nleader v=0.45\n" + extra)
    assert code == 0, out
    warning = f"{path}:6:8: warning: the leader's v reaches 0.45 m/s, above the robot's v_max={limit} m/s"
    assert (warning in out) == (limit is not None), out


@pytest.mark.parametrize(("small", "warned"), [("", True), ("robots 2, 3: profile small\n", False)])
def test_a_set_point_inside_two_footprints_is_warned_with_each_robots_own_radius(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], small: str, warned: bool
) -> None:
    # d0 = 0.23 m: less than two diffdrive radii (0.256 m), more than diffdrive + small (0.213 m).
    code, out, path = _check(tmp_path, capsys, TWO.replace("d0=0.8", "d0=0.23") + "team 3 column\n" + small)
    assert code == 0, out
    assert ("d0=0.23 m is less than two robot radii (0.256 m)" in out) == warned, out


def test_a_bad_per_robot_radius_in_scene_json_is_a_located_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = _run(tmp_path, "mixed_team", "kinematic", capsys)
    scene = json.loads((run_dir / "scene.json").read_text())
    scene["robot_profiles"][2]["radius"] = -1.0
    (run_dir / "scene.json").write_text(json.dumps(scene))
    code = main(["plot", str(run_dir), "--out", str(tmp_path / "figs")])
    out = capsys.readouterr()
    assert code == 2 and "Traceback" not in out.err
    assert "robot_profiles[2].radius" in out.err and "positive" in out.err, out.err


@pytest.mark.parametrize(("lead", "collides"), [("diffdrive", True), ("small", False)])
def test_contact_during_a_run_is_at_the_sum_of_each_robots_own_radius(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], lead: str, collides: bool
) -> None:
    # Robot 2 (small, 0.085 m) settles 0.2 m behind robot 1: inside diffdrive + small (0.213 m),
    # outside small + small (0.17 m).
    path = tmp_path / "contact.mission"
    path.write_text(
        "mission contact\nrobot small\nworld empty\ndynamics kinematic\nduration 20s\n"
        f"robot 1: profile {lead}\nteam 2 column spacing=0.5\nleader v=0.1 omega=0\n"
        "obstacle enabled=off\nserial d0=0.2 k=1\n"
    )
    out = tmp_path / "run"
    code = main(["run", str(path), "--no-plots", "--out", str(out)])
    text = capsys.readouterr()
    assert code == 0, text.out + text.err
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["collisions"] > 0) == collides, summary["collisions"]
    if collides:  # contact at 0.128 + 0.085 m, where the default 'collisions stop' holds them
        events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
        first = next(e for e in events if e.get("kind") == "collision")
        assert (first["robot"], first["with"]) == (1, 2) and 0.2 < first["distance"] < 0.213
        assert summary["min_robot_distance"] == pytest.approx(0.213, abs=2e-3)
    else:
        assert summary["min_robot_distance"] == pytest.approx(0.2, abs=2e-3)
