"""``fctl batch --plots``: every run in the gallery has its images (thumbnails by default, the
full figures with ``--plots full``), the flag's errors, and figures for reused runs."""

from __future__ import annotations

import csv
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import pytest
from PIL import Image

from fctl.cli import main

SWEEP = ["--set", "serial.d0=0.6,0.9", "--seeds", "2", "--jobs", "2", "--quiet"]
FULL = ("trajectory.png", "errors.png", "modes.png")
THUMBS = ("trajectory.thumb.png", "errors.thumb.png")


class _Gallery(HTMLParser):
    """Per table row: the run's folder (its first link) and its figure cells' (src, href)."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[dict[str, list]] = []
        self._in_body = False
        self._href = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "tbody":
            self._in_body = True
        elif tag == "tr" and self._in_body:
            self.rows.append({"run": [], "images": []})
        elif tag == "a" and self.rows and self._in_body:
            self._href = unquote(a["href"])
            if not self.rows[-1]["run"]:
                self.rows[-1]["run"].append(self._href.rstrip("/"))
        elif tag == "img" and self.rows and self._in_body and "thumb" in a.get("class", ""):
            self.rows[-1]["images"].append((unquote(a["src"]), self._href))

    def handle_endtag(self, tag: str) -> None:
        if tag == "tbody":
            self._in_body = False


def gallery(out: Path) -> list[dict[str, list]]:
    parser = _Gallery()
    parser.feed((out / "index.html").read_text())
    return parser.rows


def run_ids(out: Path) -> list[str]:
    with (out / "results.csv").open(newline="") as fh:
        return [r["run_id"] for r in csv.DictReader(fh)]


def assert_png(path: Path) -> tuple[int, int]:
    assert path.is_file(), path
    with Image.open(path) as im:
        im.verify()  # the whole file: a truncated or corrupt PNG fails here
    with Image.open(path) as im:
        assert im.format == "PNG"
        return im.size


def assert_complete(out: Path) -> list[dict[str, list]]:
    """Every run of results.csv is a gallery row whose two figures are valid PNGs on disk."""
    rows = gallery(out)
    assert [r["run"][0] for r in rows] == run_ids(out)
    for row in rows:
        assert len(row["images"]) == 2, row
        for src, href in row["images"]:
            assert_png(out / src)
            assert_png(out / href)
    return rows


def test_the_default_batch_gallery_is_complete_with_thumbnails(
    tiny_mission: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    done = fctl_batch(str(tiny_mission), *SWEEP, "--out", str(out))
    assert done.returncode == 0, done.stderr
    rows = assert_complete(out)
    assert len(rows) == 4
    for row in rows:
        run = out / row["run"][0]
        # Thumbnails shown and linked (no full-size figure yet), small ones.
        assert [src for src, _ in row["images"]] == [f"{row['run'][0]}/{t}" for t in THUMBS]
        assert [href for _, href in row["images"]] == [src for src, _ in row["images"]]
        assert all(assert_png(run / t) == (320, 240) for t in THUMBS)
        assert not any((run / f).exists() for f in FULL)
    assert "fctl plot RUN_FOLDER" in (out / "index.html").read_text()

    # The full-size figures are one command away, from the data the batch kept.
    run = out / rows[0]["run"][0]
    assert main(["plot", str(run)]) == 0
    assert all(assert_png(run / f) == (960, 720) for f in FULL)


def test_plots_full_draws_every_figure_and_the_gallery_links_them(
    tiny_mission: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    assert main(["batch", str(tiny_mission), *SWEEP, "--out", str(out), "--plots", "full"]) == 0
    rows = assert_complete(out)
    for row in rows:
        run = out / row["run"][0]
        assert all(assert_png(run / f) == (960, 720) for f in FULL)
        assert not any((run / t).exists() for t in THUMBS)
        assert [href for _, href in row["images"]] == [
            f"{row['run'][0]}/{f}" for f in ("trajectory.png", "errors.png")
        ]
    assert "fctl plot RUN_FOLDER" not in (out / "index.html").read_text()


def test_plots_none_draws_nothing_and_a_rerun_fills_the_gallery(
    tiny_mission: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    assert main(["batch", str(tiny_mission), *SWEEP, "--out", str(out), "--plots", "none"]) == 0
    assert all(r["images"] == [] for r in gallery(out))
    assert not list(out.glob("*/*/*.png")) and not (out / "plots").exists()
    # Rerun with thumbnails: every run is reused (not run again) and still gets its images.
    before = {p: p.stat().st_mtime_ns for p in out.glob("*/*/run.json")}
    assert main(["batch", str(tiny_mission), *SWEEP, "--out", str(out)]) == 0
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/*/run.json")} == before
    assert len(assert_complete(out)) == 4


def fctl_batch(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fctl", "batch", *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--plots", "full", "--no-plots"], "error: --no-plots: conflicts with --plots full"),
        (["--no-plots", "--plots", "thumbs"], "error: --no-plots: conflicts with --plots thumbs"),
        (["--plots", "thumb"], "error: argument --plots: invalid choice: 'thumb'"),
        (["--plots"], "error: argument --plots: expected one argument"),
    ],
)
def test_bad_plots_flags_exit_2_before_any_run(
    tiny_mission: Path, tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "out"
    done = fctl_batch(str(tiny_mission), *SWEEP, "--out", str(out), *args)
    assert done.returncode == 2
    assert message in done.stderr and "Traceback" not in done.stderr
    assert not out.exists()


def test_no_plots_and_plots_none_agree(tiny_mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["batch", str(tiny_mission), *SWEEP, "--out", str(out), "--no-plots", "--plots", "none"]
    assert main(args) == 0
    assert not list(out.glob("*/*/*.png"))


def test_plan_batch_keeps_the_mode_and_refuses_an_unknown_one(tiny_mission: Path) -> None:
    from fctl.batch import plan_batch
    from fctl.errors import ParameterError

    for given, kept in ((True, "full"), (False, "none"), ("thumbs", "thumbs")):
        (spec,) = plan_batch([tiny_mission], {}, (0,), plots=given)
        assert spec.plots == kept
    with pytest.raises(ParameterError, match="unknown plot mode 'small'"):
        plan_batch([tiny_mission], {}, (0,), plots="small")  # type: ignore[arg-type]


def test_run_mission_refuses_an_unknown_mode_before_running(tiny_mission: Path, tmp_path: Path) -> None:
    from fctl.run import RunOptions, run_mission

    out = tmp_path / "run"
    outcome = run_mission(tiny_mission, RunOptions(out_dir=out, plots="small"))  # type: ignore[arg-type]
    assert outcome.kind == "usage_error" and "unknown plot mode 'small'" in outcome.message
    assert not out.exists()
    outcome = run_mission(tiny_mission, RunOptions(out_dir=out, plots="thumbs"))
    assert outcome.kind == "ok"
    assert sorted(p.name for p in out.glob("*.png")) == sorted(THUMBS)
