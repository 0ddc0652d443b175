"""Issue 13, defects 1-4 and 16: nothing is written outside the output folder, no user file is
lost, and an unusable --out is a located error with exit 2."""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

import pytest
from cli_support import TINY, cli, write_mission

from fctl.safe_names import safe_name


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def test_a_mission_file_named_dot_dot_batches_inside_out(tmp_path, capsys, monkeypatch):
    # Defect 1: the stem ".." planned out/../default and emptied a user's ./default.
    work = tmp_path / "work"
    mission = write_mission(work, "...mission")
    for victim in ("default", "seed=0"):
        (work / victim).mkdir()
        (work / victim / "keep.txt").write_text("mine")
    monkeypatch.chdir(work)
    before = _tree(work)
    r = cli(capsys, "batch", mission.name, "--out", "out", "--no-plots", "--quiet", "--jobs", "1")
    assert r.code == 0, r.err
    r = cli(capsys, "batch", mission.name, "--out", "out", "--seeds", "0..0", "--no-plots", "--quiet", "--jobs", "1")
    assert r.code == 0, r.err
    assert (work / "default" / "keep.txt").read_text() == "mine"
    assert (work / "seed=0" / "keep.txt").read_text() == "mine"
    new = _tree(work) - before
    assert new and all(p.startswith("out") for p in new), sorted(new)
    assert (work / "out" / safe_name("..") / "seed=0" / "summary.json").is_file()


def test_a_mission_file_named_dot_dot_runs_inside_runs(tmp_path, capsys, monkeypatch):
    work = tmp_path / "work"
    mission = write_mission(work, "...mission")
    (work / "summary.json").write_text("a user's file")
    monkeypatch.chdir(work)
    r = cli(capsys, "run", mission.name, "--no-plots", "--quiet")
    assert r.code == 0, r.err
    assert (work / "summary.json").read_text() == "a user's file"
    assert not (work / "trajectory.csv").exists()
    (run_dir,) = (work / "runs").iterdir()
    assert run_dir.name == safe_name("..") and (run_dir / "trajectory.csv").is_file()


@pytest.mark.parametrize("stem", ["..", ".", ".hidden", "a b", "x" * 300], ids=["dotdot", "dot", "hidden", "space", "long"])
def test_every_derived_name_is_one_safe_folder(stem):
    name = safe_name(stem)
    assert name not in ("", ".", "..") and not name.startswith(".")
    assert "/" not in name and len(name) <= 130
    assert safe_name(stem) == name  # deterministic
    assert name != stem  # every one of these had to change


def test_fctl_test_keeps_absolute_and_look_alike_paths_apart(tmp_path, capsys, monkeypatch):
    # Defect 2: /srv/x.mission joined to "/_srv_x" (the filesystem root); a/b_c/x and a_b/c/x
    # shared a_b_c_x.
    one = write_mission(tmp_path / "a" / "b_c", "x.mission")
    two = write_mission(tmp_path / "a_b" / "c", "x.mission")
    out = tmp_path / "out"
    monkeypatch.chdir(tmp_path)
    r = cli(capsys, "test", str(one.resolve()), "a_b/c/x.mission", "--out", out)
    assert r.code == 0, r.out + r.err
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(folders) == 2, folders
    assert all((f / "summary.json").is_file() for f in folders)
    assert not any(Path("/").glob("_*_x*"))
    assert two.is_file()


def _hostile_urdf(folder: Path, mesh: str) -> Path:
    urdf = folder / "evil.urdf"
    urdf.write_text(
        '<robot name="evil"><link name="base"><visual><geometry>'
        f'<mesh filename="{mesh}"/></geometry></visual></link></robot>'
    )
    return urdf


@pytest.mark.parametrize("mesh", ["/etc/passwd.obj", "../../../../etc/x.obj", "package://x/y.obj"], ids=["absolute", "dotdot", "url"])
def test_urdf_meshes_outside_the_data_folders_are_refused(tmp_path, capsys, monkeypatch, mesh):
    # Defect 3: PyBullet opened mesh paths of a URDF wherever they pointed.
    folder = tmp_path / "m"
    folder.mkdir()
    _hostile_urdf(folder, mesh)
    (folder / "evil.yaml").write_text(
        (Path(__file__).parents[2] / "robots" / "ideal.yaml").read_text()
        .replace("urdf: diffdrive.urdf", "urdf: evil.urdf")
        .replace("kinematic_urdf: diffdrive_kinematic.urdf", "kinematic_urdf: evil.urdf")
    )
    mission = write_mission(folder, text=TINY.replace("robot ideal", 'robot "evil.yaml"'))
    r = cli(capsys, "run", mission, "--out", tmp_path / "out", "--no-plots", "--quiet")
    assert r.code == 2, r.err
    assert "evil.urdf" in r.err and "mesh[0].filename" in r.err and "Traceback" not in r.err
    assert not (tmp_path / "out" / "trajectory.csv").exists()


def test_render_takes_no_urdf_from_outside_the_data_folders(tmp_path, capsys):
    import json

    mission = write_mission(tmp_path)
    run_dir = tmp_path / "run"
    assert cli(capsys, "run", mission, "--out", run_dir, "--no-plots", "--quiet").code == 0
    outside = _hostile_urdf(tmp_path, "/etc/passwd.obj")
    scene = json.loads((run_dir / "scene.json").read_text())
    scene["robot"]["kinematic_urdf"] = str(outside)
    scene["robot"]["urdf"] = str(outside)
    (run_dir / "scene.json").write_text(json.dumps(scene))
    r = cli(capsys, "render", run_dir, "--out", tmp_path / "frames")
    assert r.code == 2
    assert "not in this installation's data folders" in r.err and "robot." in r.err


@pytest.mark.skipif(sys.platform == "win32", reason="symlinks and modes")
def test_fmt_keeps_a_symlink_and_the_files_mode(tmp_path, capsys):
    # Defect 4: fmt replaced a symlinked mission by a regular file and reset its mode.
    target = tmp_path / "real.mission"
    target.write_text("team   2 column\nserial\n")
    os.chmod(target, 0o640)
    link = tmp_path / "link.mission"
    link.symlink_to(target.name)
    r = cli(capsys, "fmt", link)
    assert r.code == 0 and "reformatted" in r.err
    assert link.is_symlink() and os.readlink(link) == target.name
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert target.read_text().startswith("team 2 column")
    assert not list(tmp_path.glob("*.part"))


@pytest.mark.parametrize("command", ["run", "batch", "test"])
def test_out_that_is_a_file_or_below_a_file_is_a_located_error(tmp_path, capsys, command):
    # Defect 16: tracebacks in run, batch and test.
    mission = write_mission(tmp_path)
    afile = tmp_path / "afile"
    afile.write_text("keep")
    extra = ["--no-plots", "--quiet"] if command != "test" else []
    for out, words in ((afile, "names an existing file"), (afile / "x", "lies below a file")):
        r = cli(capsys, command, mission, "--out", out, *extra)
        assert r.code == 2, (command, r.out, r.err)
        assert str(out) in r.err and words in r.err and "Traceback" not in r.err
    assert afile.read_text() == "keep"


@pytest.mark.parametrize("command", ["run", "batch", "test"])
def test_out_on_a_read_only_filesystem_is_a_located_error(tmp_path, capsys, monkeypatch, command):
    # A read-only mount cannot be made without privileges: the file system's answer to mkdir is
    # injected instead (EROFS, as a read-only mount gives it), below the CLI.
    import errno

    mission = write_mission(tmp_path)
    real_mkdir = Path.mkdir

    def read_only(self, *args, **kwargs):
        if "ro_mount" in str(self):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", read_only)
    extra = ["--no-plots", "--quiet"] if command != "test" else []
    r = cli(capsys, command, mission, "--out", tmp_path / "ro_mount" / "out", *extra)
    assert r.code == 2, (r.out, r.err)
    assert "ro_mount" in r.err and "Read-only file system" in r.err and "Traceback" not in r.err


@pytest.mark.parametrize("command", ["run", "batch", "test"])
def test_an_empty_out_is_refused(tmp_path, capsys, monkeypatch, command):
    mission = write_mission(tmp_path / "m")
    monkeypatch.chdir(tmp_path)
    r = cli(capsys, command, mission, "--out", "")  # argparse's own refusal: exit status 2
    assert r.code == 2
    assert "--out: empty path" in r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]
