"""The figures of docs/families.md, from one batch of this folder's four missions.

    fctl batch missions/examples/families --seeds 0..2 --out runs/families
    python missions/examples/families/compare_figure.py runs/families docs/images

Each mission declares its noise sweep (``sweep mocap.noise in ...``; serial.mission sweeps its
neighbour sensor's ``noise_d`` and ``noise_beta``, of which the figure keeps the matched pairs,
noise_beta in rad = noise_d in m, the angle that noise across a 1 m link makes).

- ``families_vs_noise.png``: the steady shape error of each law against the noise sigma, mean
  and spread (min to max) over the seeds. The shape error is the RMS distance of the robots
  from the best-fitting copy of the shape; (a) fits a similar copy (translation, rotation and
  scale removed: each family is compared on what all of them can hold, since the distance law
  leaves the rotation free and the bearing law the scale), (b) a translated copy only (what
  each law leaves free shows as error). Steady: averaged over the run's last third.
- ``families_convergence.png``: each family's own error against time (log scale), noise-free
  and at the missions' 0.02, seed 0, with the slowest rate ``fctl.graph.theory`` predicts for
  the sampled law.

The script prints every number it plots (the tables of docs/families.md).
"""

from __future__ import annotations

import csv
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from fctl.graph.theory import consensus_rates, desired_positions, distance_rates
from fctl.plot.figure import house_style
from fctl.results import families
from fctl.results.rundir import RunData, open_run
from fctl.scenario.links import Links

FloatArray = NDArray[np.float64]
LAWS = ("consensus", "distance", "bearing", "serial")
# The sweep parameter that is each mission's noise sigma (serial: its distance noise, kept only
# where the bearing noise matches it).
NOISE = {"consensus": "mocap.noise", "distance": "mocap.noise", "bearing": "cam.noise", "serial": "neighbour.noise_d"}
STEADY_FRACTION = 1 / 3
CONVERGENCE_NOISE = 0.02
ANCHOR = 5.0  # s


def _positions(run: RunData) -> FloatArray:
    columns = [run.column_of(i + 1) for i in range(run.n_robots)]
    return families.stacked(run.x[:, columns], run.y[:, columns])


def _complex(p: FloatArray) -> NDArray[np.complex128]:
    z: NDArray[np.complex128] = p[..., 0] + 1j * p[..., 1]
    return z


def shape_error(p: FloatArray, shape: FloatArray, *, similar: bool) -> FloatArray:
    """(T,) RMS over robots of |p_i - q_i|, q the copy of ``shape`` nearest p: translated only,
    or (``similar``) translated, rotated and scaled. In the plane a rotation with a scale is a
    complex factor a, and the least-squares a for centred points is <c, p> / <c, c>."""
    z = _complex(p)
    z = z - z.mean(axis=1, keepdims=True)
    c = _complex(shape)
    c = c - c.mean()
    a = (np.conj(c)[None, :] * z).sum(axis=1) / np.sum(np.abs(c) ** 2) if similar else np.ones(len(z))
    residual = z - a[:, None] * c[None, :]
    out: FloatArray = np.sqrt(np.mean(np.abs(residual) ** 2, axis=1))
    return out


def _steady(run: RunData, similar: bool) -> float:
    links = run.links
    assert links is not None, run.path  # every mission of the folder has links
    p = _positions(run)
    error = shape_error(p, desired_positions(links.links, run.n_robots), similar=similar)
    start = int(len(error) * (1 - STEADY_FRACTION))
    return float(np.mean(error[start:]))


def _rows(batch: Path) -> list[dict[str, str]]:
    with (batch / "results.csv").open(newline="") as fh:
        return [r for r in csv.DictReader(fh) if r["status"] != "failed"]


def _kept(row: Mapping[str, str]) -> bool:
    if row["mission"] != "serial":
        return True
    return float(row["neighbour.noise_d"]) == float(row["neighbour.noise_beta"])


def steady_errors(batch: Path, similar: bool) -> dict[str, dict[float, list[float]]]:
    """law -> noise sigma -> the steady shape error of each seed's run."""
    table: dict[str, dict[float, list[float]]] = {law: {} for law in LAWS}
    for row in _rows(batch):
        law = row["mission"]
        if law not in table or not _kept(row):
            continue
        sigma = float(row[NOISE[law]])
        table[law].setdefault(sigma, []).append(_steady(open_run(batch / row["run_id"]), similar))
    return table


def _draw_vs_noise(ax: plt.Axes, table: Mapping[str, Mapping[float, Sequence[float]]], title: str) -> None:
    for law, by_sigma in table.items():
        sigmas = sorted(by_sigma)
        values = [np.array(by_sigma[s]) for s in sigmas]
        mean = [float(v.mean()) for v in values]
        ax.fill_between(sigmas, [v.min() for v in values], [v.max() for v in values], alpha=0.2)
        ax.plot(sigmas, mean, marker="o", label=law)
        for s, v in zip(sigmas, values, strict=True):
            print(f"{title[:3]} {law:9s} sigma={s:<5g} mean={v.mean():.4g} min={v.min():.4g} max={v.max():.4g} n={len(v)}")
    ax.set_xlabel("sensor noise sigma (m per coordinate; rad for bearings)")
    ax.set_title(title)
    ax.set_yscale("log")
    ax.legend()


def noise_figure(batch: Path, out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    _draw_vs_noise(axes[0], steady_errors(batch, similar=True), "(a) similarity-invariant shape error")
    _draw_vs_noise(axes[1], steady_errors(batch, similar=False), "(b) translation removed only")
    axes[0].set_ylabel("steady shape error (m, mean over the last third)")
    fig.suptitle("four laws, one team of six, the same sensor noise (3 seeds each)")
    _save(fig, out)


def _run_of(batch: Path, law: str, sigma: float) -> RunData:
    for row in _rows(batch):
        if row["mission"] == law and _kept(row) and float(row[NOISE[law]]) == sigma and row["seed"] == "0":
            return open_run(batch / row["run_id"])
    raise SystemExit(f"{batch}: no run of {law} at noise {sigma}, seed 0")


def _gain_and_period(run: RunData, law: str) -> tuple[float, float]:
    modes = run.summary["parameters"]["automaton"]["modes"]
    k = float(next(iter(modes.values()))[law]["k"])
    return k, 1.0 / float(run.summary["control_rate"])


def _consensus_error(run: RunData) -> FloatArray:
    links = run.links
    assert links is not None
    e = families.displacement_error(_positions(run), desired_positions(links.links, run.n_robots))
    return families.team_norm(e)


def _link_error(measure: Callable[[FloatArray, Links], FloatArray]) -> Callable[[RunData], FloatArray]:
    def error(run: RunData) -> FloatArray:
        links = run.links
        assert links is not None
        return families.link_rms(measure(_positions(run), links.links))

    return error


def _slowest(run: RunData, law: str) -> float | None:
    links = run.links
    assert links is not None
    k, dt = _gain_and_period(run, law)
    if law == "consensus":
        rates = consensus_rates(links.links, run.n_robots, k, dt)[1:]
    elif law == "distance":
        rates = distance_rates(links.links, run.n_robots, k, dt)
    else:
        return None
    return min(m.sampled for m in rates if m.sampled is not None)


PANELS: Mapping[str, tuple[str, Callable[[RunData], FloatArray]]] = {
    "consensus": ("||E||_F (m)", _consensus_error),
    "distance": ("RMS of |p_a - p_b| - d (m)", _link_error(families.distance_error)),
    "bearing": ("RMS of |g - g*|", _link_error(families.bearing_error)),
}


def convergence_figure(batch: Path, out: Path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (law, (label, error)) in zip(axes, PANELS.items(), strict=True):
        for sigma in (0.0, CONVERGENCE_NOISE):
            run = _run_of(batch, law, sigma)
            values = error(run)
            ax.semilogy(run.t, values, label=f"noise {sigma:g}")
            print(f"con {law:9s} sigma={sigma:<5g} start={values[0]:.4g} t=10s {values[run.tick_at(10.0)]:.4g} end={values[-1]:.4g}")
        rate = _slowest(run, law)
        if rate is not None:
            # Anchored once the faster modes have died out, so the line shows the slope only.
            t, anchor = run.t, run.tick_at(ANCHOR)
            ax.semilogy(t, values[anchor] * np.exp(-rate * (t - t[anchor])), "k--", lw=1, label=f"slowest sampled rate {rate:.4g}/s")
            print(f"con {law:9s} predicted slowest sampled rate {rate:.6g}/s")
        else:
            p = _positions(_run_of(batch, law, 0.0))
            drift, growth = float(families.centroid_drift(p).max()), float(families.scale_change(p)[-1])
            ax.plot([], [], " ", label=f"noise 0: centroid drift {drift:.1e} m, scale change {growth:+.1e} m")
            print(f"con {law:9s} noise 0: max centroid drift {drift:.3g} m, final scale change {growth:.3g} m")
        ax.set_title(law)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
        ax.set_ylim(bottom=max(ax.get_ylim()[0], 1e-12))
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("each family converging (physics, six omni robots, seed 0)")
    _save(fig, out)


def _save(fig: plt.Figure, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with house_style():
        fig.tight_layout()
        fig.savefig(out, dpi=fig.dpi)
    plt.close(fig)
    print(out)


def main(batch: Path, images: Path) -> None:
    noise_figure(batch, images / "families_vs_noise.png")
    convergence_figure(batch, images / "families_convergence.png")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: compare_figure.py BATCH_DIR IMAGES_DIR")
    main(Path(sys.argv[1]), Path(sys.argv[2]))
