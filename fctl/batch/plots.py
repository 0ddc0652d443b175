"""A batch's aggregate figures in ``plots/``: each metric against each swept parameter (mean and
spread over seeds and the other parameters) and a heat map over each pair of parameters.

Files are named ``<mission>__<metric>__vs__<param>.png`` and
``<mission>__<metric>__<p1>_x_<p2>.png``; only parameters that take two or more values in a
mission's runs are plotted, and failed runs are left out (a partial run's numbers would skew the
means). Titles begin with the mission's name. A batch of two or more missions (a user's law
against eq. (3)) also puts them on shared figures, one series per mission labelled with its
name: ``missions__<metric>.png`` (each mission's runs side by side) and
``missions__<metric>__vs__<param>.png`` for a parameter swept in two or more missions.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path

from fctl.batch.results import Row

# Two figures per parameter keep a 3-parameter sweep at a dozen PNGs: how well the formation
# holds over the run's second half, and how long it takes to get there (fctl.metrics). Not
# min_robot_distance: in most runs it is the start spacing, a flat line.
DEFAULT_METRICS = ("error_rms_window", "settle_time")


def _has_number(rows: Sequence[Row], key: str) -> bool:
    for row in rows:
        value = row.get(key)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            return True
    return False


def check_metrics(metrics: Sequence[str]) -> tuple[str, ...]:
    """``metrics`` if each is a results.csv metric, else ParameterError with a suggestion.

    Checked before a batch runs, so a typo costs a second, not the batch.
    """
    from fctl.errors import ParameterError, did_you_mean
    from fctl.metrics import known_metrics

    known = known_metrics()
    for m in metrics:
        if m not in known and not m.startswith("mode_time_"):
            raise ParameterError(
                "metric",
                f"unknown metric {m!r}; choose a results.csv column: {', '.join(known)}, mode_time_<mode>",
                hint=did_you_mean(m, known),
            )
    return tuple(dict.fromkeys(metrics))


def draw_aggregates(
    rows: Sequence[Row],
    params: Sequence[str],
    out_dir: Path,
    metrics: Sequence[str] = DEFAULT_METRICS,
    formats: Sequence[str] = ("png",),
) -> list[Path]:
    """Write the aggregate figures of ``rows`` (results.csv rows) into ``out_dir``; returns the paths.

    Each 1-D figure pools over the seeds and the other swept parameters, and says so.
    """
    from fctl.plot.aggregate import plot_heatmap, plot_metric_vs_param
    from fctl.plot.figure import save_figure

    written: list[Path] = []
    usable = [r for r in rows if r.get("status") != "failed"]
    for mission in dict.fromkeys(str(r["mission"]) for r in usable):
        mine = [r for r in usable if r["mission"] == mission]
        swept = [p for p in params if len({str(r.get(p)) for r in mine if p in r}) >= 2]
        for metric in (m for m in metrics if _has_number(mine, m)):
            for p in swept:
                others = [q for q in swept if q != p]
                fig = plot_metric_vs_param(mine, p, metric, pooled=others, subject=mission)
                written += save_figure(fig, out_dir, f"{mission}__{metric}__vs__{p}", formats)
            for p1, p2 in itertools.combinations(swept, 2):
                others = [q for q in swept if q not in (p1, p2)]
                fig = plot_heatmap(mine, p1, p2, metric, pooled=others, subject=mission)
                written += save_figure(fig, out_dir, f"{mission}__{metric}__{p1}_x_{p2}", formats)
    return written + _across_missions(usable, params, out_dir, metrics, formats)


def _swept_in(rows: Sequence[Row], param: str) -> bool:
    return len({str(r.get(param)) for r in rows if param in r}) >= 2


def _across_missions(
    rows: Sequence[Row],
    params: Sequence[str],
    out_dir: Path,
    metrics: Sequence[str],
    formats: Sequence[str],
) -> list[Path]:
    """The figures that put every mission of the batch on one axes, a series per mission."""
    from fctl.plot.aggregate import plot_metric_vs_param
    from fctl.plot.figure import save_figure

    missions = list(dict.fromkeys(str(r["mission"]) for r in rows))
    if len(missions) < 2:
        return []
    subject = " vs ".join(missions)
    mine = {m: [r for r in rows if r["mission"] == m] for m in missions}
    shared = [p for p in params if sum(_swept_in(mine[m], p) for m in missions) >= 2]
    written: list[Path] = []
    for metric in (m for m in metrics if _has_number(rows, m)):
        pooled = [p for p in params if _swept_in(rows, p)]
        fig = plot_metric_vs_param(
            rows, "mission", metric, hue="mission", pooled=pooled, subject=subject
        )
        written += save_figure(fig, out_dir, f"missions__{metric}", formats)
        for p in shared:
            others = [q for q in pooled if q != p]
            fig = plot_metric_vs_param(
                rows, p, metric, hue="mission", pooled=others, subject=subject
            )
            written += save_figure(fig, out_dir, f"missions__{metric}__vs__{p}", formats)
    return written
