"""Off-screen renders: the projection, and robots found in the image where it puts them."""

from __future__ import annotations

import json
import logging
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fctl.cli.figures import cli_render
from fctl.errors import ParameterError
from fctl.plot.style import robot_rgb
from fctl.render import encode, frame_ticks, project, render_run
from fctl.render.camera import chase_camera, look_at, perspective, top_camera
from fctl.render.scene import egl_works

POSES = [(0.0, 0.0, 0.0), (1.0, 0.5, math.pi / 2), (-0.8, -0.6, math.pi)]
# Top face of the fctl robot: base frame at the axle (wheel radius 0.035 m above ground),
# chassis box 0.08 m tall centred 0.025 m above the base frame.
ROBOT_TOP = 0.035 + 0.025 + 0.04
GROUND_RGB = (237, 237, 230)  # fctl.sim.build.GROUND_RGBA in 0-255


@pytest.fixture
def scene_run(tmp_path: Path) -> Path:
    """Three robots standing still at POSES for 5 ticks, on the empty world."""
    from fctl.paths import resolve_reference
    from fctl.scenario.robot import load_profile
    from fctl.scenario.world import World

    d = tmp_path / "still"
    d.mkdir()
    rows = [
        "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
    ]
    for k in range(5):
        for rid, (x, y, th) in enumerate(POSES, start=1):
            rows.append(f"{0.1 * k},{rid},{rid - 1},{x},{y},{th},0,0,hold,1,0,0,1,0,0,0.8,0,1.5")
    (d / "trajectory.csv").write_text("\n".join(rows) + "\n")
    scene = {
        "world": World.from_dict({"name": "empty"}).to_dict(),
        "robot": load_profile(resolve_reference("diffdrive", "robots", None)).to_dict(),
        "modes": ["hold"],
        "sensors": {
            "neighbour": {"range": 1.0, "fov": 2.0},
            "obstacle": {"rays": 5, "fov": 3.0, "range": 0.8},
        },
    }
    (d / "scene.json").write_text(json.dumps(scene))
    return d


def _chroma(rgb: np.ndarray | tuple[int, ...]) -> np.ndarray:
    a = np.asarray(rgb, dtype=float)[:3]
    return a / max(a.sum(), 1.0)


def _is_robot(pixel: np.ndarray, rid: int) -> bool:
    """The tiny renderer shades a robot's colour by lighting: compare hue, not brightness."""
    near_robot = np.linalg.norm(_chroma(pixel) - _chroma(robot_rgb(rid)))
    near_ground = np.linalg.norm(_chroma(pixel) - _chroma(GROUND_RGB))
    return (
        near_robot < 0.08
        and near_robot < near_ground
        and np.abs(pixel.astype(int) - GROUND_RGB).max() > 40
    )


def test_matrices_match_pybullet() -> None:
    import pybullet as p

    np.testing.assert_allclose(
        look_at((1, 2, 3), (0, 0, 0), (0, 0, 1)),
        p.computeViewMatrix((1, 2, 3), (0, 0, 0), (0, 0, 1)),
        atol=1e-6,
    )
    np.testing.assert_allclose(
        perspective(50, 1.5, 0.1, 30), p.computeProjectionMatrixFOV(50, 1.5, 0.1, 30), atol=1e-6
    )


def test_project() -> None:
    cam = top_camera((-2.0, 2.0, -1.0, 1.0), 320, 240)
    px = project([[0, 0, 0], [2.0, 0, 0], [0, 1.0, 0], [0, 0, 1e6]], cam.view, cam.proj, 320, 240)
    assert px[0] == pytest.approx([160, 120])
    assert px[1][0] > 300 and px[1][1] == pytest.approx(120)  # +x is to the right
    assert px[2][1] < 120  # +y is up the image (row 0 at the top)
    assert np.isnan(px[3]).all()  # behind the camera


def test_robots_are_where_the_projection_says(scene_run: Path, tmp_path: Path) -> None:
    _check_robot_pixels(scene_run, tmp_path, "tiny")


@pytest.mark.skipif(not egl_works(), reason="no working EGL driver here")
def test_egl_renders_robots_where_the_projection_says(scene_run: Path, tmp_path: Path) -> None:
    _check_robot_pixels(scene_run, tmp_path, "egl")


def _check_robot_pixels(scene_run: Path, tmp_path: Path, renderer: str) -> None:
    written = render_run(
        scene_run,
        tmp_path / "top",
        size=(320, 240),
        overlays=(),
        gif=False,
        stride=4,
        renderer=renderer,
    )
    assert [p.name for p in written] == ["frame_0000.png", "frame_0001.png"]
    image = np.asarray(Image.open(written[0]).convert("RGB"))
    assert image.shape == (240, 320, 3)
    from fctl.results import load_run, run_limits, world_geometry

    run = load_run(scene_run)
    x0, x1, y0, y1 = run_limits(run, world_geometry(run.scene), 3.0 * run.robot_radius + 0.1)
    cam = top_camera((x0, x1, y0, y1), 320, 240)  # the camera render_run frames the run with
    centres = project([[x, y, ROBOT_TOP] for x, y, _ in POSES], cam.view, cam.proj, 320, 240)
    for rid, (col, row) in enumerate(centres, start=1):
        assert _is_robot(image[int(round(row)), int(round(col))], rid), (
            f"R{rid} not at {col:.0f},{row:.0f}"
        )
        # ... and only that robot's colour there.
        others = [r for r in (1, 2, 3) if r != rid]
        assert not any(_is_robot(image[int(round(row)), int(round(col))], r) for r in others)
    # A point 0.5 m from every robot is ground: its hue, lit to some brightness (the OpenGL
    # renderer lights the ground differently from the tiny one).
    ((col, row),) = project([[0.2, -0.6, 0.0]], cam.view, cam.proj, 320, 240)
    ground = image[int(row), int(col)]
    assert np.linalg.norm(_chroma(ground) - _chroma(GROUND_RGB)) < 0.02 and ground.min() > 150
    if renderer == "tiny":
        assert np.abs(ground.astype(int) - GROUND_RGB).max() < 25


def test_chase_camera_sees_its_robot(scene_run: Path, tmp_path: Path) -> None:
    written = render_run(
        scene_run, tmp_path / "chase", camera="chase", robot=2, overlays=(), gif=False, stride=10,
        size=(320, 240),
    )
    image = np.asarray(Image.open(written[0]).convert("RGB"))
    cam = chase_camera(POSES[1], 320, 240)
    ((col, row),) = project([[POSES[1][0], POSES[1][1], ROBOT_TOP]], cam.view, cam.proj, 320, 240)
    assert 100 < col < 220 and row > 120  # ahead of the camera, in the lower middle
    assert _is_robot(image[int(round(row)), int(round(col))], 2)


def test_overlays_gif_and_missing_encoder(
    scene_run: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
) -> None:
    monkeypatch.setattr(encode.shutil, "which", lambda name: None)
    import fctl.render as render

    monkeypatch.setattr(render, "find_ffmpeg", lambda: None)
    # Asking for an MP4 without an encoder is an error before any frame is rendered.
    with pytest.raises(ParameterError, match="no video encoder") as err:
        render_run(scene_run, tmp_path / "o", size=(160, 120), stride=2, mp4=True)
    assert "imageio-ffmpeg" in str(err.value)
    assert not (tmp_path / "o").exists()
    assert cli_render(scene_run, tmp_path / "o", size=(160, 120), mp4=True) == 2
    written = render_run(scene_run, tmp_path / "o", size=(160, 120), stride=2)
    names = [p.name for p in written]
    assert names == ["frame_0000.png", "frame_0001.png", "frame_0002.png", "render.gif"]
    with Image.open(tmp_path / "o" / "render.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (160, 120)
    # The FOV overlay tints the ground in front of R2 (heading +y) with R2's colour.
    plain = render_run(
        scene_run, tmp_path / "p", size=(160, 120), stride=10, overlays=(), gif=False
    )[0]
    with_fov = render_run(
        scene_run, tmp_path / "f", size=(160, 120), stride=10, overlays=("fov",), gif=False
    )[0]
    from fctl.results import load_run, run_limits, world_geometry

    run = load_run(scene_run)
    cam = top_camera(
        run_limits(run, world_geometry(run.scene), 3.0 * run.robot_radius + 0.1), 160, 120
    )
    ((col, row),) = project([[1.0, 0.85, 0.0]], cam.view, cam.proj, 160, 120)
    assert 0 <= col < 160 and 0 <= row < 120
    a = np.asarray(Image.open(plain).convert("RGB"))[int(row), int(col)].astype(int)
    b = np.asarray(Image.open(with_fov).convert("RGB"))[int(row), int(col)].astype(int)
    assert np.abs(a - b).max() > 10
    assert np.linalg.norm(_chroma(b) - _chroma(robot_rgb(2))) < np.linalg.norm(
        _chroma(a) - _chroma(robot_rgb(2))
    )


def test_egl_falls_back(
    scene_run: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
) -> None:
    import fctl.render.scene as scene

    monkeypatch.setattr(scene, "egl_works", lambda: False)
    with caplog.at_level(logging.WARNING, logger="fctl.render"):
        written = render_run(
            scene_run, tmp_path / "e", size=(80, 60), stride=10, renderer="egl", gif=False
        )
    assert len(written) == 1 and "tiny renderer" in caplog.text


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"camera": "side"}, "unknown camera 'side'"),
        ({"camera": "chase", "robot": 7}, "robot 7 is not in this run"),
        ({"overlays": ("trail",)}, "did you mean trails?"),
        ({"size": (0, 10)}, "image size"),
    ],
    ids=["camera", "robot", "overlay", "size"],
)
def test_cli_render_bad_input(
    scene_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], kwargs, message: str
) -> None:
    assert cli_render(scene_run, tmp_path / "x", **kwargs) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_render(scene_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_render(scene_run, size=(80, 60), stride=0.2) == 0  # seconds: t = 0, 0.2, 0.4
    out = capsys.readouterr().out
    assert "3 frames in" in out and "render.gif" in out
    assert (scene_run / "render" / "frame_0002.png").is_file()


def test_frame_ticks() -> None:
    t = np.arange(0.0, 10.0001, 0.05)
    assert frame_ticks(t, None, 2.0) == [0, 40, 80, 120, 160, 200]
    assert frame_ticks(t, 50, None) == [0, 50, 100, 150, 200]
    assert len(frame_ticks(t, None, None)) <= 60


def test_stale_frames_are_replaced(scene_run: Path, tmp_path: Path) -> None:
    render_run(scene_run, tmp_path / "s", size=(40, 30), stride=1, overlays=(), gif=False)
    render_run(scene_run, tmp_path / "s", size=(40, 30), stride=4, overlays=(), gif=False)
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == [
        "frame_0000.png",
        "frame_0001.png",
    ]


def test_cli_render_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_render(tmp_path) == 2
    assert "trajectory.csv is missing" in capsys.readouterr().err


def test_mp4_is_written_when_an_encoder_is_installed(scene_run: Path, tmp_path: Path) -> None:
    from fctl.render.encode import find_ffmpeg

    ffmpeg = find_ffmpeg()
    if ffmpeg is None:
        pytest.skip("no MP4 encoder: pip install 'fctl[video]'")
    written = render_run(scene_run, tmp_path / "o", size=(160, 120), stride=2, mp4=True)
    mp4 = tmp_path / "o" / "render.mp4"
    assert mp4 in written
    probe = subprocess.run([ffmpeg, "-i", str(mp4)], capture_output=True, text=True)
    assert "Video: h264" in probe.stderr and "160x120" in probe.stderr
