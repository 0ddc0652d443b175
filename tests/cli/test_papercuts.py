"""Papercuts of the command line, each through ``python -m fctl`` or ``fctl.cli.main``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from fctl.cli import main

MISSION = """\
mission cuts
world empty
robot ideal
dynamics kinematic
team 2 at (0, 0, 0), (-0.8, 0, 0)
leader v=0.2 omega=0
duration 2s
serial d0=0.8 beta0=0 k=0.5
"""


def fctl(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fctl", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("cuts")
    (base / "cuts.mission").write_text(MISSION)
    r = fctl("run", "cuts.mission", "--out", "run", "--no-plots", cwd=base)
    assert r.returncode == 0, r.stderr
    # PyBullet's C banner is not on stdout (nor anywhere).
    assert "pybullet build time" not in r.stdout + r.stderr
    return base / "run"


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    import fctl

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"fctl {fctl.__version__}"


def test_plot_size_dpi_title_and_legend(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "fig"
    argv = ["plot", str(run_dir), "--out", str(out), "--size", "4x3", "--dpi", "50"]
    assert main([*argv, "--title", "My run", "--legend", "inside"]) == 0
    with Image.open(out / "trajectory.png") as im:
        assert im.size == (200, 150)
    from fctl.plot import load_run, plot_trajectory
    from fctl.plot.figure import place_legend

    fig = place_legend(plot_trajectory(load_run(run_dir), title="My run"), "inside")
    assert fig.legends == [] and fig.axes[0].get_legend() is not None
    assert fig.axes[0].get_title() == "My run"
    fig = place_legend(plot_trajectory(load_run(run_dir)), "none")
    assert fig.legends == [] and fig.axes[0].get_legend() is None
    assert main([*argv, "--legend", "none", "--title", ""]) == 0


def test_plot_bad_size_exits_2(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(run_dir), "--size", "big"])
    assert exc.value.code == 2
    assert "expected WIDTHxHEIGHT in inches" in capsys.readouterr().err


def test_check_takes_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.mission").write_text(MISSION)
    (tmp_path / "sub" / "b.mission").write_text(MISSION.replace("cuts", "other"))
    assert main(["check", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"{tmp_path / 'a.mission'}: ok" in out and f"{tmp_path / 'sub' / 'b.mission'}: ok" in out
    (tmp_path / "empty").mkdir()
    assert main(["check", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "no .mission files" in err and "Is a directory" not in err


def test_fmt_check_shows_a_diff_and_keeps_trailing_comments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.mission"
    text = "mission m   # the name\n# own line\nserial d0=0.8   k=1  # gains\n"
    path.write_text(text)
    assert main(["fmt", "--check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "-serial d0=0.8   k=1  # gains" in out
    assert "+serial d0=0.8 k=1  # gains" in out
    assert path.read_text() == text
    assert main(["fmt", str(path)]) == 0
    assert path.read_text().splitlines() == [
        "mission m  # the name",
        "",
        "# own line",
        "serial d0=0.8 k=1  # gains",
    ]
    assert main(["fmt", "--check", str(path)]) == 0


def test_mp4_without_an_encoder_exits_2(run_dir: Path, tmp_path: Path) -> None:
    # An empty PATH and no imageio-ffmpeg on the import path: no encoder can be found.
    env_code = (
        "import sys, builtins\n"
        "real = builtins.__import__\n"
        "def guard(name, *a, **k):\n"
        "    if name == 'imageio_ffmpeg': raise ImportError(name)\n"
        "    return real(name, *a, **k)\n"
        "builtins.__import__ = guard\n"
        "import os; os.environ['PATH'] = ''\n"
        "from fctl.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", env_code, "render", str(run_dir), "--out", str(tmp_path / "r"), "--mp4"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2
    assert "no video encoder found" in r.stderr and "imageio-ffmpeg" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "r").exists()


def test_render_default_size(run_dir: Path, tmp_path: Path) -> None:
    r = fctl("render", str(run_dir), "--out", str(tmp_path / "r"), "--stride", "10", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "pybullet build time" not in r.stdout + r.stderr
    with Image.open(tmp_path / "r" / "frame_0000.png") as im:
        assert im.size == (640, 480)


def test_graph_banner_free_and_run_summary(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is True
