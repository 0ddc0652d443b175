"""The figure of docs/extending.md: a user's pursuit law against eq. (3), from one batch.

    fctl batch missions/examples/pursuit.mission missions/examples/pursuit_serial.mission \\
        --set leader.omega=0,0.025,0.05,0.075,0.1 --seeds 0..2 --out runs/pursuit_vs_serial
    python missions/examples/pursuit_figure.py runs/pursuit_vs_serial docs/images/pursuit_vs_serial.png

Plots each mission's final formation error (mean over followers, mean and spread over seeds)
against the leader's turn rate, one line per mission, from the batch's results.csv.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from fctl.plot.aggregate import plot_metric_vs_param
from fctl.plot.figure import house_style


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def main(batch: Path, out: Path) -> None:
    with (batch / "results.csv").open(newline="") as fh:
        rows = [{k: _value(v) for k, v in r.items()} for r in csv.DictReader(fh) if r["status"] != "failed"]
    fig = plot_metric_vs_param(rows, "leader.omega", "final_position_error_mean", hue="mission")
    ax = fig.axes[0]
    ax.set_xlabel("leader turn rate omega (rad/s)")
    ax.set_ylabel("final formation error (m)")
    ax.set_yscale("log")
    ax.set_title("a user's pursuit law against eq. (3): final formation error")
    out.parent.mkdir(parents=True, exist_ok=True)
    with house_style():
        fig.savefig(out, dpi=fig.dpi)
    print(out)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
