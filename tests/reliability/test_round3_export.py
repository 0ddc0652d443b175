"""Issue 22, items 3, 5, 17 and 23: ``fctl export`` never costs a file (the run's own files, an
existing file without --force, a folder as -o, no ``.part`` left), a rerun clears old exports,
a damaged run folder is a located error, and MCAP laser scans say "no return" as +inf."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from cli_support import TINY, cli, write_mission

FORMATS = ("mcap", "parquet", "npz")


@pytest.fixture(scope="module")
def logged_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real two-robot run with sensed.npz (rays that hit the other robot, rays that hit nothing)."""
    from fctl.cli import main

    root = tmp_path_factory.mktemp("export")
    out = root / "run"
    assert main(["run", str(write_mission(root)), "--out", str(out), "--log-rays", "--no-plots"]) == 0
    return out


@pytest.fixture
def run_dir(logged_run: Path, tmp_path: Path) -> Path:
    """A fresh copy of ``logged_run`` to damage."""
    copy = tmp_path / "run"
    shutil.copytree(logged_run, copy)
    return copy


def leftovers(*folders: Path) -> list[Path]:
    """Temporary files of a write (``x.part``, ``.x.1234.part``) anywhere under ``folders``."""
    return [p for folder in folders for p in folder.rglob("*") if ".part" in p.name]


def assert_no_traceback(text: str) -> None:
    # ValueError, TypeError, OverflowError, BadZipFile...: a Python exception's name or trace.
    assert "Traceback" not in text and "Error" not in text and "struct.error" not in text, text


# ---- item 3: nothing overwritten -----------------------------------------------------------


@pytest.mark.parametrize(
    "name",
    ["trajectory.csv", "events.jsonl", "summary.json", "scene.json", "sensed.npz", "trajectory.png", "view.html"],
)
@pytest.mark.parametrize("force", [False, True], ids=["plain", "force"])
def test_export_never_replaces_a_run_file(run_dir: Path, capsys, name: str, force: bool) -> None:
    # Before: -o RUN/trajectory.csv replaced the run's data with the export and exited 0.
    target = run_dir / name
    if not target.exists():
        target.write_bytes(b"figure")  # a figure fctl plot would have drawn
    before = target.read_bytes()
    r = cli(capsys, "export", run_dir, "--format", "mcap", "-o", target, *(["--force"] if force else []))
    assert r.code == 2, r.err
    assert f"{target}: error: is one of the run's own files" in r.err
    assert "not even with --force" in r.err
    assert target.read_bytes() == before
    assert leftovers(run_dir) == []


def test_a_run_file_reached_through_another_path_is_refused(run_dir: Path, tmp_path: Path, capsys) -> None:
    link = tmp_path / "same_run"
    link.symlink_to(run_dir, target_is_directory=True)
    before = (run_dir / "summary.json").read_bytes()
    for target in (run_dir / ".." / "run" / "summary.json", link / "summary.json"):
        r = cli(capsys, "export", run_dir, "--format", "npz", "-o", target, "--force")
        assert r.code == 2 and "is one of the run's own files" in r.err, r.err
    assert (run_dir / "summary.json").read_bytes() == before


@pytest.mark.parametrize("fmt", FORMATS)
def test_an_existing_file_needs_force(run_dir: Path, tmp_path: Path, capsys, fmt: str) -> None:
    # Before: -o mission.mission replaced the mission with the export.
    mission = write_mission(tmp_path / "lab", "mine.mission")
    r = cli(capsys, "export", run_dir, "--format", fmt, "-o", mission)
    assert r.code == 2
    assert f"{mission}: error: already exists (pass --force to replace it)" in r.err
    assert mission.read_text() == TINY
    forced = cli(capsys, "export", run_dir, "--format", fmt, "-o", mission, "--force")
    assert forced.code == 0, forced.err
    assert mission.read_bytes() != TINY.encode() and mission.stat().st_size > 0
    assert leftovers(tmp_path) == []


def test_the_default_name_is_replaced_only_with_force(run_dir: Path, capsys) -> None:
    assert cli(capsys, "export", run_dir, "--format", "parquet").code == 0
    again = cli(capsys, "export", run_dir, "--format", "parquet")
    assert again.code == 2 and "trajectory.parquet: error: already exists" in again.err
    assert cli(capsys, "export", run_dir, "--format", "parquet", "--force").code == 0


@pytest.mark.parametrize("where", ["folder", "dot", "root"])
def test_a_folder_as_output_is_refused(run_dir: Path, tmp_path: Path, monkeypatch, capsys, where: str) -> None:
    # Before: -o DIR left DIR/out.mcap.part; -o / and -o . were tracebacks.
    folder = tmp_path / "exports"
    folder.mkdir()
    monkeypatch.chdir(folder)
    target = {"folder": str(folder), "dot": ".", "root": "/"}[where]
    r = cli(capsys, "export", run_dir, "--format", "mcap", "-o", target)
    assert r.code == 2, r.err
    assert f"{target}: error: -o names a folder; it names the file to write" in r.err
    assert "Traceback" not in r.err
    assert list(folder.iterdir()) == [] and leftovers(run_dir) == []


def test_an_interrupted_export_leaves_nothing(run_dir: Path, tmp_path: Path, monkeypatch, capsys) -> None:
    # Ctrl-C halfway through the file: the earlier export stays whole and no temporary is left.
    import fctl.export.foxglove as foxglove

    target = tmp_path / "kept.mcap"
    target.write_bytes(b"an earlier export")
    real = foxglove.stamp
    count = iter(range(10**6))

    def interrupted(t: float) -> dict[str, int]:
        # stamp() times every message: the 50th comes with the file half written.
        if next(count) == 50:
            raise KeyboardInterrupt
        return real(t)

    monkeypatch.setattr(foxglove, "stamp", interrupted)
    r = cli(capsys, "export", run_dir, "--format", "mcap", "-o", target, "--force")
    assert r.code == 1 and "fctl: interrupted" in r.err
    assert target.read_bytes() == b"an earlier export"
    assert leftovers(tmp_path) == []


# ---- item 5: a rerun clears the old run's exports -------------------------------------------


def test_a_rerun_clears_the_exports_of_the_run_before(tmp_path: Path, capsys) -> None:
    mission = write_mission(tmp_path)
    out = tmp_path / "out"
    assert cli(capsys, "run", mission, "--out", out, "--no-plots").code == 0
    for fmt in FORMATS:
        assert cli(capsys, "export", out, "--format", fmt).code == 0
    assert cli(capsys, "export", out, "--format", "npz", "-o", out / "mine.npz").code == 0
    assert cli(capsys, "run", mission, "--out", out, "--no-plots", "--seed", "3").code == 0
    assert not (out / "run.mcap").exists()
    assert not (out / "run.npz").exists()
    assert not (out / "trajectory.parquet").exists()
    # Only the default names are fctl's to remove: an export the user named stays.
    assert (out / "mine.npz").exists()


# ---- item 17: damaged run folders ------------------------------------------------------------


def _event(t_text: str) -> str:
    return '{"t": ' + t_text + ', "robot": 1, "kind": "collision", "with": "obstacle"}\n'


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize(
    "t_text", ['"abc"', "null", "NaN", "1e300", "-1", "Infinity", "true", "1" + "0" * 400],
    ids=["string", "null", "nan", "huge", "negative", "infinite", "bool", "huge_int"],
)  # fmt: skip
def test_a_bad_event_time_is_a_located_error(run_dir: Path, capsys, fmt: str, t_text: str) -> None:
    (run_dir / "events.jsonl").write_text(_event("0.5") + _event(t_text))
    r = cli(capsys, "export", run_dir, "--format", fmt)
    assert r.code == 2, r.err
    assert f"{run_dir / 'events.jsonl'}: line 2: error: 't' must be" in r.err
    assert_no_traceback(r.err)
    assert leftovers(run_dir) == []
    assert not (run_dir / "run.mcap").exists() and not (run_dir / "run.npz").exists()


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("bad", ["nan", "-0.5", "inf"])
def test_a_bad_trajectory_time_is_a_located_error(run_dir: Path, capsys, fmt: str, bad: str) -> None:
    path = run_dir / "trajectory.csv"
    lines = path.read_text().splitlines(keepends=True)
    lines[5] = bad + lines[5][lines[5].index(",") :]
    path.write_text("".join(lines))
    r = cli(capsys, "export", run_dir, "--format", fmt)
    assert r.code == 2, r.err
    assert f"{path}: line 6, column t: error: must be a time" in r.err
    assert_no_traceback(r.err)
    assert leftovers(run_dir) == []


def _sensed_arrays(run_dir: Path) -> dict[str, np.ndarray]:
    with np.load(run_dir / "sensed.npz") as z:
        return {k: z[k] for k in z.files}


def _damage_sensed(run_dir: Path, how: str) -> str:
    """Damage sensed.npz in one way; returns what the error must say."""
    path = run_dir / "sensed.npz"
    if how == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
        return "sensed.npz: error: unreadable"
    if how == "npy":
        with path.open("wb") as fh:
            np.save(fh, np.zeros(3))
        return "sensed.npz: error: not an .npz archive"
    if how == "symlink":
        path.unlink()
        path.symlink_to("/etc/passwd")
        return "sensed.npz: error: is a symbolic link"
    arrays = _sensed_arrays(run_dir)
    if how == "nan_point":
        arrays["start"] = arrays["start"].copy()
        arrays["start"][3, 0] = np.nan
        expect = "sensed.npz: start: error: points must be finite"
    elif how == "nan_time":
        arrays["t"] = arrays["t"].copy()
        arrays["t"][1] = np.nan
        expect = "sensed.npz: t: error: cast times"
    elif how == "short_rays":
        arrays["start"], arrays["end"] = arrays["start"][:5], arrays["end"][:5]
        expect = "sensed.npz: fraction: error: expected 5 values"
    elif how == "short_offsets":
        arrays["ray_offset"] = arrays["ray_offset"][:-3]
        expect = "sensed.npz: ray_offset: error: expected"
    else:
        del arrays["fraction"]
        expect = "sensed.npz: fraction: error: missing from the archive"
    np.savez_compressed(path, **arrays)
    return expect


@pytest.mark.parametrize(
    "how",
    ["truncated", "npy", "symlink", "nan_point", "nan_time", "short_rays", "short_offsets", "missing"],
)
def test_a_damaged_sensed_log_is_a_located_error(run_dir: Path, capsys, how: str) -> None:
    expect = _damage_sensed(run_dir, how)
    r = cli(capsys, "export", run_dir, "--format", "mcap")
    assert r.code == 2, r.err
    assert expect in r.err
    assert "root:" not in r.err  # /etc/passwd is not quoted
    assert_no_traceback(r.err)
    assert leftovers(run_dir) == [] and not (run_dir / "run.mcap").exists()


# ---- item 23: laser scans ---------------------------------------------------------------------


def _mcap(path: Path) -> tuple[set[str], list[tuple[str, bytes]]]:
    from mcap.reader import make_reader

    with path.open("rb") as fh:
        reader = make_reader(fh)
        topics = {c.topic for c in reader.get_summary().channels.values()}
        return topics, [(c.topic, m.data) for _, c, m in reader.iter_messages()]


def _strict_json(data: bytes) -> dict:
    """JSON as the standard has it: NaN/Infinity literals are refused."""

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON literal {name}")

    return json.loads(data, parse_constant=refuse)


def test_a_ray_that_hit_nothing_is_no_return_in_the_scan(run_dir: Path, capsys) -> None:
    # Before: a ray without a hit was reported at the sensor's range: a false arc in Foxglove.
    assert cli(capsys, "export", run_dir, "--format", "mcap").code == 0
    _, messages = _mcap(run_dir / "run.mcap")
    scans = [_strict_json(data) for topic, data in messages if topic == "/scan"]
    sensed = _sensed_arrays(run_dir)
    fractions, robots, offsets = sensed["fraction"], sensed["ray_robot"], sensed["ray_offset"]
    want = [
        fractions[lo:hi][robots[lo:hi] == rid]
        for lo, hi in zip(offsets[:-1], offsets[1:], strict=True)
        for rid in dict.fromkeys(robots[lo:hi].tolist())
    ]
    assert len(scans) == len(want)
    hits = misses = 0
    for scan, fraction in zip(scans, want, strict=True):
        ranges = np.array(scan["ranges"])
        miss = fraction == 65535
        assert np.all(np.isposinf(ranges[miss]))
        assert np.all(np.isfinite(ranges[~miss])) and np.all(ranges[~miss] < 1.6)
        hits, misses = hits + int((~miss).sum()), misses + int(miss.sum())
    assert hits > 0 and misses > 0  # the run has both kinds (rays reach the other robot)


def test_without_a_sensed_log_there_is_no_scan_topic_and_a_note(tmp_path: Path, capsys) -> None:
    # Before: an empty /scan channel, while docs/architecture.md promised laser scans.
    out = tmp_path / "run"
    assert cli(capsys, "run", write_mission(tmp_path), "--out", out, "--no-plots").code == 0
    r = cli(capsys, "export", out, "--format", "mcap")
    assert r.code == 0, r.err
    assert "no /scan topic" in r.err and "--log-rays" in r.err
    topics, messages = _mcap(out / "run.mcap")
    assert "/scan" not in topics and "/robots" in topics
    assert messages
