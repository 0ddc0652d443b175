"""Batch figures: mean and spread over seeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fctl.errors import ParameterError
from fctl.plot.aggregate import plot_heatmap, plot_metric_vs_param, read_results, summarise


def _rows() -> list[dict[str, str]]:
    # error = d0 + noise_beta + seed / 10: mean over seeds 0..2 is d0 + noise_beta + 0.1.
    rows = []
    for d0 in ("0.5", "0.8", "1.2"):
        for noise in ("0", "0.1"):
            for seed in range(3):
                err = float(d0) + float(noise) + seed / 10
                rows.append(
                    {
                        "d0": d0,
                        "noise_beta": noise,
                        "seed": str(seed),
                        "error": repr(err),
                        "dynamics": "kinematic",
                    }
                )
    rows.append(
        {"d0": "0.5", "noise_beta": "0", "seed": "9", "error": "", "dynamics": "kinematic"}
    )  # failed run
    return rows


def test_summarise_groups_repeats() -> None:
    stats = summarise(_rows(), ["d0"], "error")
    s = stats[(0.8,)]
    assert s.n == 6
    assert s.mean == pytest.approx(0.8 + 0.05 + 0.1)
    assert s.high - s.mean == pytest.approx(
        np.std([0.8 + n + k / 10 for n in (0, 0.1) for k in range(3)], ddof=1)
    )
    assert summarise(_rows(), ["d0"], "error", spread="minmax")[(0.5,)].low == pytest.approx(0.5)


def test_metric_vs_param_with_hue() -> None:
    fig = plot_metric_vs_param(_rows(), "d0", "error", hue="noise_beta")
    ax = fig.axes[0]
    means = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    assert [line.get_label() for line in means] == ["noise_beta = 0", "noise_beta = 0.1"]
    np.testing.assert_allclose(means[1].get_xdata(), [0.5, 0.8, 1.2])
    np.testing.assert_allclose(means[1].get_ydata(), [0.7, 1.0, 1.4])
    assert ax.get_xlabel() == "d0 [m]" and ax.get_ylabel() == "error"


def test_categorical_param() -> None:
    rows = [{"solver": s, "error": str(v)} for s, v in (("a", 1), ("b", 2), ("a", 3))]
    ax = plot_metric_vs_param(rows, "solver", "error").axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a", "b"]


def test_heatmap_grid(tmp_path: Path) -> None:
    fig = plot_heatmap(_rows(), "d0", "noise_beta", "error")
    grid = fig.axes[0].images[0].get_array()
    assert grid.shape == (2, 3)
    np.testing.assert_allclose(grid, [[0.6, 0.9, 1.3], [0.7, 1.0, 1.4]])
    fig.savefig(tmp_path / "h.png", dpi=50)
    with Image.open(tmp_path / "h.png") as im:
        assert im.size == (320, 240)


def test_unknown_column_suggests_a_name() -> None:
    with pytest.raises(ParameterError, match="did you mean error"):
        plot_metric_vs_param(_rows(), "d0", "eror")


def test_read_results(tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    path.write_text("d0,seed,error\n0.5,0,0.1\n0.5,1,0.3\n")
    rows = read_results(path)
    assert plot_metric_vs_param(rows, "d0", "error").axes[0].get_lines()[
        -1
    ].get_ydata() == pytest.approx([0.2])


def test_a_pooled_plot_says_what_it_pools() -> None:
    # Each d0 point pools 3 seeds x 2 values of noise_beta: 6 runs (the failed row has no value).
    fig = plot_metric_vs_param(_rows(), "d0", "error", pooled=["noise_beta"])
    title = fig.axes[0].get_title()
    assert "6 runs per point: 3 seeds x 2 values of noise_beta" in title
    assert "4 seeds" not in title


def test_units_on_both_axes_and_the_colour_bar() -> None:
    rows = [
        {"serial.k": k, "noise_beta": n, "seed": "0", "error_rms_window": repr(float(k) + float(n))}
        for k in ("0.5", "1")
        for n in ("0", "0.1")
    ]
    ax = plot_metric_vs_param(rows, "serial.k", "error_rms_window").axes[0]
    assert ax.get_xlabel() == "serial.k [-]"
    assert ax.get_ylabel() == "error_rms_window [m]"
    fig = plot_heatmap(rows, "serial.k", "noise_beta", "error_rms_window")
    assert fig.axes[0].get_ylabel() == "noise_beta [rad]"
    assert fig.axes[1].get_ylabel() == "error_rms_window (mean) [m]"


@pytest.mark.parametrize(
    ("values", "log"),
    [(("0.1", "1", "10"), True), (("1", "2", "4", "8"), True), (("0.5", "1", "1.5"), False), (("1", "10"), False)],
    ids=["decades", "doubling", "linear", "two-points"],
)
def test_a_geometric_sweep_gets_a_log_axis(values: tuple[str, ...], log: bool) -> None:
    rows = [{"k": v, "seed": "0", "error": str(i)} for i, v in enumerate(values)]
    ax = plot_metric_vs_param(rows, "k", "error").axes[0]
    assert ax.get_xscale() == ("log" if log else "linear")
