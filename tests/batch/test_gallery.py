"""index.html: escaping, and in headless Chromium, that every image loads and headers sort."""

from __future__ import annotations

import json
import subprocess
from html.parser import HTMLParser
from pathlib import Path

from batch_fakes import fake_runner
from chromium_support import FLAGS, chromium

from fctl.batch import plan_batch, run_batch
from fctl.batch.gallery import render_gallery
from fctl.cli import main

CHROMIUM_FLAGS = (
    *FLAGS,
    "--virtual-time-budget=5000",
    "--dump-dom",
)


def no_sweep(path: Path) -> tuple[tuple, tuple]:
    return (), ()


class _Page(HTMLParser):
    """The self-test verdict and the table's cells (data-sort or text) in DOM order."""

    def __init__(self) -> None:
        super().__init__()
        self.verdict = ""
        self.heads: list[str] = []
        self.rows: list[list[str]] = []
        self._in: str | None = None
        self._cell: dict[str, str] | None = None
        self._text = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "pre" and a.get("id") == "selftest":
            self._in = "verdict"
        elif tag == "th":
            self.heads.append(a.get("data-column", ""))
        elif tag == "tr" and self.heads:
            self.rows.append([])
        elif tag == "td":
            self._cell, self._text = a, ""

    def handle_endtag(self, tag: str) -> None:
        if tag == "pre":
            self._in = None
        elif tag == "td" and self._cell is not None:
            self.rows[-1].append(self._cell.get("data-sort", self._text.strip()))
            self._cell = None

    def handle_data(self, data: str) -> None:
        if self._in == "verdict":
            self.verdict += data
        elif self._cell is not None:
            self._text += data


def open_in_chromium(page: Path, fragment: str, tmp_path: Path) -> _Page:
    cmd = [
        chromium(),
        *CHROMIUM_FLAGS,
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
        f"{page.as_uri()}#{fragment}",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=90, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    parsed = _Page()
    parsed.feed(done.stdout)
    assert parsed.verdict, (
        f"no self-test verdict in the page:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    )
    return parsed


def test_gallery_images_load_and_headers_sort_in_chromium(tmp_path: Path) -> None:
    mission = tmp_path / "tiny.mission"
    mission.write_text("parallel d0=0.8\n")
    specs = plan_batch(
        [mission], {"a": ["2", "10", "1"], "b": ["0.5", "1.5"]}, (0, 1), read_sweep=no_sweep
    )
    result = run_batch(
        specs,
        tmp_path / "out",
        jobs=2,
        runner=fake_runner,
        metrics=("final_position_error_mean", "min_robot_distance"),
    )
    assert len(result.plots) == 6  # 2 metrics x (a, b, a x b)

    page = open_in_chromium(result.index_html, "selftest=final_position_error_mean", tmp_path)
    verdict = json.loads(page.verdict)
    assert verdict["broken"] == []
    assert verdict["images"] == 2 * len(specs) + len(result.plots)
    assert verdict["rows"] == len(specs)
    assert all(verdict["columns"].values()) and {
        "run",
        "a",
        "seed",
        "final_position_error_mean",
    } <= set(verdict["columns"])
    assert verdict["pass"] is True

    # Checked here too, not only by the page's own script: the DOM it left is sorted.
    col = page.heads.index("final_position_error_mean")
    values = [float(r[col]) for r in page.rows]
    assert values == sorted(values) and values != [
        float(r[col]) for r in sorted(page.rows, key=lambda r: r[0])
    ]


def test_a_broken_image_fails_the_self_test(tmp_path: Path) -> None:
    mission = tmp_path / "tiny.mission"
    mission.write_text("parallel d0=0.8\n")
    specs = plan_batch([mission], {"a": ["1", "2"]}, (0,), read_sweep=no_sweep)
    result = run_batch(specs, tmp_path / "out", jobs=2, runner=fake_runner, aggregate_plots=False)
    (tmp_path / "out" / specs[0].run_id / "errors.png").write_bytes(b"not a png")
    verdict = json.loads(open_in_chromium(result.index_html, "selftest", tmp_path).verdict)
    assert verdict["pass"] is False
    assert verdict["broken"] == [f"{specs[0].run_id}/errors.png"]


def test_gallery_escapes_what_it_shows(tmp_path: Path) -> None:
    row = {
        "run_id": "m/k=1",
        "mission": "m",
        "k": "<b>1</b>",
        "seed": 0,
        "status": "failed",
        "reason": 'x <script>alert("no")</script>',
    }
    text = render_gallery(tmp_path, [row], ["k"])
    assert "<script>alert" not in text and "&lt;script&gt;alert(&quot;no&quot;)" in text
    assert "&lt;b&gt;1&lt;/b&gt;" in text
    assert "http" not in text.replace("http-equiv", ""), "no external resources"


def test_gallery_of_real_runs_with_their_plots(tiny_mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["batch", str(tiny_mission), "--set", "serial.d0=0.6,0.9", "--seeds", "1"]
    assert main([*args, "--jobs", "2", "--out", str(out), "--quiet"]) == 0
    verdict = json.loads(open_in_chromium(out / "index.html", "selftest=seed", tmp_path).verdict)
    assert verdict["pass"] is True, verdict
    assert verdict["images"] == 2 * 2 + 2  # two runs' trajectory and errors, two aggregates
    # Every run's page is written and linked from its row.
    html = (out / "index.html").read_text()
    for d0 in ("0.6", "0.9"):
        run = f"tiny/serial.d0={d0}__seed=0"
        assert (out / run / "view.html").is_file()
        assert f'href="{run}/view.html"' in html.replace("%3D", "=")
