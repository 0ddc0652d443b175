"""Per-run plots in a batch: the share of a sweep's wall time that its figures take.

    python bench/batch_plots.py [--before /work/main] [--jobs 2] [--rounds 5] [--full] [--figures]

The sweep is the issue's: ``missions/paper/fig5_serial.mission`` over 4 values of ``serial.k``
and 4 seeds (16 runs), 20 s kinematic. Each configuration is one ``python -m fctl batch`` in a
fresh process and a fresh folder (nothing reused), timed from the outside (wall time: start-up,
fork server, runs, results, gallery). (CPU time is no steadier here: on the shared 2-core
machine the same batch's CPU time varied by a third under the other processes' load.) A
configuration is a checkout (``--before``, e.g. the main branch, and this one), with or without
plots (``--no-plots``); ``--full`` adds this checkout's ``--plots full``. In each round a
checkout's batches run back to back (their order and the checkouts' rotating), and give one

    share = (with - without) / with

so that the load of the shared machine, which drifts over minutes, cancels; the table shows
the median share over the rounds (and its range), with the median times. A share is the part
of the sweep's wall time spent on plots: per-run figures (in the workers), aggregate
figures, view.html pages and the gallery (in the batch process). ``--figures`` also times one
run's full figures against its thumbnails (CPU time of one process, alternating), in forks of a
process prepared like the batch's fork server. The sweep's expectations about the 30 s mark
fail at 20 s (exit status 1): a run that *failed* stops the benchmark.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
# Run as a script, this folder comes first on sys.path: it is dropped (no bench script may shadow
# a library module), and fctl comes from this checkout, whatever PYTHONPATH says.
sys.path[:] = [str(HERE)] + [p for p in sys.path if Path(p or ".").resolve() != HERE / "bench"]
MISSION = HERE / "missions" / "paper" / "fig5_serial.mission"
SWEEP = ["--set", "serial.k=0.3,0.5,0.7,0.9", "--seeds", "4", "--duration", "20"]


@dataclass(frozen=True)
class Config:
    label: str
    tree: Path
    plots: tuple[str, ...]  # extra arguments: () for the checkout's default plots


def run_once(config: Config, jobs: int, out: Path) -> float:
    """Wall seconds of one batch of the sweep."""
    cmd = [sys.executable, "-m", "fctl", "batch", str(MISSION), *SWEEP]
    cmd += ["--dynamics", "kinematic", "--jobs", str(jobs), "--out", str(out), "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(config.tree))
    start = time.perf_counter()
    # cwd: ``-m`` puts the working directory first on sys.path, before PYTHONPATH.
    done = subprocess.run(
        [*cmd, *config.plots], cwd=config.tree, env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - start
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if done.returncode not in (0, 1) or len(rows) != 16 or any(r["status"] == "failed" for r in rows):
        raise SystemExit(f"{config.label}: the batch failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
    return wall


def figure_costs(run_dir: Path, rounds: int) -> None:
    """CPU seconds of one run's full figures (``draw_run``) and its thumbnails, each drawn in a
    fresh fork of a process prepared like a drawing batch's fork server (``fctl.batch.preload_plots``),
    alternating; medians. This checkout only."""
    import fctl.batch.preload_plots  # noqa: F401 - the fork server's imports, warm-up, frozen heap
    from fctl.plot.draw import draw_run
    from fctl.plot.thumbs import draw_thumbnails

    def in_fork(draw: object) -> float:
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:
            start = time.process_time()
            draw(run_dir, Path(tempfile.mkdtemp()))  # type: ignore[operator]
            os.write(write, repr(time.process_time() - start).encode())
            os._exit(0)
        os.waitpid(pid, 0)
        return float(os.read(read, 64))

    costs: dict[str, list[float]] = {"full (trajectory, errors, modes)": [], "thumbnails (trajectory, errors)": []}
    for _ in range(rounds):
        for values, draw in zip(costs.values(), (draw_run, draw_thumbnails), strict=True):
            values.append(in_fork(draw))
    print(f"\none run's figures, {run_dir.name}, CPU s in a fresh fork, median of {rounds}:\n")
    print("| figures | CPU s |\n|---|---|")
    for name, values in costs.items():
        print(f"| {name} | {statistics.median(values):.3f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, default=Path("/work/main"), help="checkout to compare with ('' for none)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--full", action="store_true", help="also time this checkout's --plots full")
    ap.add_argument("--figures", action="store_true", help="also time one run's full figures against its thumbnails")
    a = ap.parse_args()
    trees = [("before", a.before)] if str(a.before) not in ("", ".") else []
    trees.append(("after", HERE))
    # One group per checkout, its batches run back to back so that each round's share compares
    # batches made under the same load; "without" is the group's first member.
    groups: list[list[Config]] = []
    for name, tree in trees:
        groups.append([Config(f"{name} without", tree, ("--no-plots",)), Config(f"{name} with plots", tree, ())])
    if a.full:
        groups[-1].append(Config("after --plots full", HERE, ("--plots", "full")))
    root = Path(tempfile.mkdtemp(prefix="fctl-bench-plots-"))
    times: dict[str, list[float]] = {c.label: [] for g in groups for c in g}
    for name, tree in trees:
        head = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        print(f"{name}: {tree} at {head.stdout.strip() or 'an unknown commit'}")
    print(f"load average before: {os.getloadavg()[0]:.2f}", flush=True)
    for g in groups:  # each checkout once, with plots: file caches warm, not timed
        run_once(g[1], a.jobs, root / f"warm-{g[1].label.replace(' ', '_')}")
    for k in range(a.rounds):
        for g in groups[k % len(groups) :] + groups[: k % len(groups)]:
            for c in g[k % len(g) :] + g[: k % len(g)]:
                times[c.label].append(run_once(c, a.jobs, root / f"{k}-{c.label.replace(' ', '_')}"))
        print(f"round {k + 1}/{a.rounds} done", file=sys.stderr, flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(f"sweep: {MISSION.relative_to(HERE)} {' '.join(SWEEP)} --dynamics kinematic --jobs {a.jobs}; "
          f"{a.rounds} rounds\n")  # fmt: skip
    print("| checkout | without plots, s (median) | with plots, s (median) | plots' share (median of rounds) | range over rounds |")
    print("|---|---|---|---|---|")
    for g in groups:
        base = times[g[0].label]
        for c in g[1:]:
            shares = [(w - b) / w for w, b in zip(times[c.label], base, strict=True)]
            print(f"| {c.label.removesuffix(' with plots')} | {statistics.median(base):.2f} | "
                  f"{statistics.median(times[c.label]):.2f} | {statistics.median(shares):.0%} | "
                  f"{min(shares):.0%} to {max(shares):.0%} |")  # fmt: skip
    if a.figures:
        run_dir = sorted((root / "0-after_without").glob("*/*/"))[0]
        figure_costs(run_dir, max(a.rounds, 5))
    print("\nevery round, s: " + "; ".join(f"{k}: " + " ".join(f"{t:.1f}" for t in v) for k, v in times.items()))


if __name__ == "__main__":
    main()
