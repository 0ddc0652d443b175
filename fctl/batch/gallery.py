"""``index.html``: a self-contained gallery of a batch, opened straight from the disk.

One table row per run: its id (a link to the run's folder), parameters, seed, status, thumbnails
of the run's trajectory and error figures (``<figure>.thumb.png``, which a batch draws by
default, linking to the full-size ``<figure>.png`` when the run has it; relative links, so the
folder can be moved or zipped as a whole), the headline metrics and the reason a run failed.
The batch's aggregate figures sit above the table. Clicking a column header (or Enter on it)
sorts the table by that column, numerically when every cell is a number, again for descending;
empty cells stay last. The script is inline: no CDN, no server.

Opened as ``index.html#selftest`` (or ``#selftest=COLUMN``) the page checks itself once loaded:
every image decoded (``naturalWidth > 0``), and each sortable header sorts ascending on a click
and descending on the next. It leaves the table sorted ascending by COLUMN (default ``run``) and
writes its verdict as JSON into ``<pre id="selftest">``, which ``chromium --headless --dump-dom``
prints.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from pathlib import Path
from urllib.parse import quote

from fctl.batch.results import Row
from fctl.plot.kinds import GALLERY_FIGURES, thumbnail_name
from fctl.results.record import write_atomic

# Metrics shown in the table (the rest are in results.csv): accuracy, safety, sensing, cost.
TABLE_METRICS = (
    "final_position_error_mean",
    "final_position_error_max",
    "min_robot_distance",
    "min_obstacle_distance",
    "collisions",
    "lost_count",
    "switches_total",
    "run_wall_time",
)
RUN_FIGURES = GALLERY_FIGURES

_STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.5em; }
.aggregates { display: flex; flex-wrap: wrap; gap: 1em; }
.aggregates figure { margin: 0; } .aggregates img { width: 360px; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; max-width: 360px; overflow-wrap: anywhere; }
table { border-collapse: collapse; }
th, td { border: 1px solid #ddd; padding: 3px 6px; vertical-align: middle; }
th { background: #f3f3f3; position: sticky; top: 0; }
th:not(.nosort) { cursor: pointer; user-select: none; }
th[aria-sort=ascending]::after { content: " \\25B2"; } th[aria-sort=descending]::after { content: " \\25BC"; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.reason { min-width: 14em; max-width: 28em; font-size: 0.85em; overflow-wrap: anywhere; }
img.thumb { width: 160px; height: auto; display: block; }
tr.ok td.status { color: #176b2c; } tr.expectation_failed td.status { color: #9a6200; }
tr.failed td.status { color: #b3261e; font-weight: 600; }
"""

_SCRIPT = r"""
"use strict";
(function () {
  const table = document.getElementById("runs");
  const heads = Array.from(table.tHead.rows[0].cells);
  const key = (row, i) => {
    const cell = row.cells[i];
    return cell.dataset.sort !== undefined ? cell.dataset.sort : cell.textContent.trim();
  };
  const isNumber = (s) => s !== "" && Number.isFinite(Number(s));
  const numericColumn = (keys) => keys.every((k) => k === "" || isNumber(k));
  // Compares two non-empty keys of one column: numbers as numbers, text with digits in order.
  const compare = (a, b, numeric) =>
    numeric ? Number(a) - Number(b) : a.localeCompare(b, undefined, { numeric: true });

  function sortBy(i, direction) {
    const body = table.tBodies[0];
    const rows = Array.from(body.rows);
    const keys = rows.map((r) => key(r, i));
    const numeric = numericColumn(keys);
    const sign = direction === "descending" ? -1 : 1;
    const order = rows.map((_, j) => j);
    order.sort((a, b) => {
      const ka = keys[a], kb = keys[b];
      if (ka === "" || kb === "") return (ka === "") - (kb === "") || a - b;
      return sign * compare(ka, kb, numeric) || a - b; // ties keep their current order
    });
    order.forEach((j) => body.appendChild(rows[j]));
    heads.forEach((h) => h.removeAttribute("aria-sort"));
    heads[i].setAttribute("aria-sort", direction);
  }

  heads.forEach((th, i) => {
    if (th.classList.contains("nosort")) return;
    th.tabIndex = 0;
    const toggle = () =>
      sortBy(i, th.getAttribute("aria-sort") === "ascending" ? "descending" : "ascending");
    th.addEventListener("click", toggle);
    th.addEventListener("keydown", (e) => {
      if (e.key === "Enter" || e.key === " ") { e.preventDefault(); toggle(); }
    });
  });

  function inOrder(i, sign) {
    const keys = Array.from(table.tBodies[0].rows).map((r) => key(r, i));
    const numeric = numericColumn(keys);
    const filled = keys.filter((k) => k !== "");
    const emptiesLast = keys.slice(0, filled.length).every((k) => k !== "");
    return emptiesLast && filled.every((k, j) => j === 0 || sign * compare(filled[j - 1], k, numeric) <= 0);
  }

  function selftest(finalColumn) {
    const images = Array.from(document.images);
    const broken = images
      .filter((im) => !(im.complete && im.naturalWidth > 0))
      .map((im) => im.getAttribute("src"));
    const columns = {};
    heads.forEach((th, i) => {
      if (th.classList.contains("nosort")) return;
      th.click();
      const up = inOrder(i, 1) && th.getAttribute("aria-sort") === "ascending";
      th.click();
      const down = inOrder(i, -1) && th.getAttribute("aria-sort") === "descending";
      columns[th.dataset.column] = up && down;
    });
    const last = heads.find((th) => th.dataset.column === finalColumn);
    if (last) {
      while (last.getAttribute("aria-sort") !== "ascending") last.click();
    }
    const verdict = {
      pass: broken.length === 0 && images.length > 0 && !!last && Object.values(columns).every(Boolean),
      images: images.length,
      broken: broken,
      columns: columns,
      final: last ? { column: finalColumn, direction: "ascending" } : null,
      rows: table.tBodies[0].rows.length,
    };
    const out = document.getElementById("selftest");
    out.textContent = JSON.stringify(verdict);
    out.hidden = false;
  }

  const m = /^#selftest(?:=(.+))?$/.exec(location.hash);
  if (m) {
    const finalColumn = m[1] ? decodeURIComponent(m[1]) : "run";
    window.addEventListener("load", () => selftest(finalColumn));
  }
})();
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _url(path: str) -> str:
    return quote(path, safe="/=,._-+~")


def _number_cell(value: object) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f'<td class="num" data-sort="">{_e("" if value is None else value)}</td>'
    if isinstance(value, float) and not math.isfinite(value):
        return '<td class="num" data-sort=""></td>'
    shown = f"{value:.4g}" if isinstance(value, float) else str(value)
    return f'<td class="num" data-sort="{_e(repr(value))}">{_e(shown)}</td>'


def _head(name: str, sortable: bool = True) -> str:
    cls = "" if sortable else ' class="nosort"'
    return f'<th scope="col" data-column="{_e(name)}"{cls}>{_e(name)}</th>'


def _figure_files(out_dir: Path, run_id: str, figure: str) -> tuple[str | None, str]:
    """(the image a row shows, the one it links to) for one of a run's figures, relative to
    ``out_dir``: the thumbnail a batch drew (``fctl.plot.thumbs``) and the full-size figure
    (``fctl.plot.draw_run``, or ``fctl plot`` later), each standing in for the other when it is
    missing; (None, "") when the run has neither."""
    full = f"{run_id}/{figure}.png"
    thumb = f"{run_id}/{thumbnail_name(figure)}"
    has_full, has_thumb = (out_dir / full).is_file(), (out_dir / thumb).is_file()
    if not (has_full or has_thumb):
        return None, ""
    return (thumb if has_thumb else full), (full if has_full else thumb)


def render_gallery(
    out_dir: Path, rows: Sequence[Row], params: Sequence[str], aggregates: Sequence[Path] = ()
) -> str:
    """The gallery's HTML for ``rows`` (results.csv rows) of the batch in ``out_dir``."""
    metrics = [m for m in TABLE_METRICS if any(m in r for r in rows)]
    counts = {
        s: sum(r["status"] == s for r in rows) for s in ("ok", "expectation_failed", "failed")
    }
    parts = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>fctl batch {_e(out_dir.name)}</title>",
        f"<style>{_STYLE}</style></head><body>",
        f"<h1>fctl batch <code>{_e(out_dir.name)}</code></h1>",
        f"<p>{len(rows)} runs: {counts['ok']} ok, {counts['expectation_failed']} with a failed expectation, "
        f'{counts["failed"]} failed. All numbers: <a href="results.csv">results.csv</a>.</p>',
    ]
    if aggregates:
        parts.append('<h2>Over the sweep</h2><div class="aggregates">')
        for path in aggregates:
            rel = _url(path.relative_to(out_dir).as_posix())
            parts.append(
                f'<figure><a href="{rel}"><img src="{rel}" alt="{_e(path.stem)}"></a>'
                f"<figcaption>{_e(path.stem)}</figcaption></figure>"
            )
        parts.append("</div>")
    # The thumbnails come right after the parameters and the outcome: they are what one scans.
    heads = [
        _head("run"),
        _head("mission"),
        *(_head(p) for p in params),
        _head("seed"),
        _head("status"),
    ]
    heads += [_head(f, sortable=False) for f in RUN_FIGURES]
    heads.append(_head("view", sortable=False))
    heads += [*(_head(m) for m in metrics), _head("reason")]
    parts.append(f'<h2>Runs</h2><table id="runs"><thead><tr>{"".join(heads)}</tr></thead><tbody>')
    thumbs_only = False
    for row in rows:
        run_id = str(row["run_id"])
        cells = [
            f'<td><a href="{_url(run_id)}/">{_e(run_id)}</a></td>',
            f"<td>{_e(row['mission'])}</td>",
            *(f"<td>{_e(row.get(p, ''))}</td>" for p in params),
            _number_cell(row.get("seed")),
            f'<td class="status">{_e(row["status"])}</td>',
        ]
        for figure in RUN_FIGURES:
            shown, target = _figure_files(out_dir, run_id, figure)
            if shown is None:
                cells.append("<td></td>")
                continue
            thumbs_only = thumbs_only or target == shown and shown.endswith(".thumb.png")
            cells.append(
                f'<td><a href="{_url(target)}"><img class="thumb" src="{_url(shown)}" alt="{_e(figure)} of {_e(run_id)}"></a></td>'
            )
        view = f"{run_id}/view.html"  # written by ``fctl.view.write_view``
        cells.append(
            f'<td><a class="view" href="{_url(view)}">view</a></td>'
            if (out_dir / view).is_file()
            else "<td></td>"
        )
        cells += [
            *(_number_cell(row.get(m)) for m in metrics),
            f'<td class="reason">{_e(row.get("reason", ""))}</td>',
        ]
        parts.append(f'<tr class="{_e(row["status"])}">{"".join(cells)}</tr>')
    parts.append("</tbody></table>")
    if thumbs_only:
        # After the table, where one looks for it having clicked a thumbnail.
        parts.append(
            '<p class="note">Thumbnails only: draw a run\'s full-size figures (trajectory, errors, '
            "modes) with <code>fctl plot RUN_FOLDER</code>, or run the batch with "
            "<code>--plots full</code>.</p>"
        )
    parts.append('<pre id="selftest" hidden></pre>')
    parts.append(f"<script>{_SCRIPT}</script></body></html>")
    return "\n".join(parts) + "\n"


def write_gallery(
    out_dir: Path, rows: Sequence[Row], params: Sequence[str], aggregates: Sequence[Path] = ()
) -> Path:
    """Write ``out_dir/index.html`` atomically; returns its path."""
    path = out_dir / "index.html"
    write_atomic(path, render_gallery(out_dir, rows, params, aggregates))
    return path
