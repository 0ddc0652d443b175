"""Per-run plots in a batch: the share of a sweep's wall time that its figures take.

    python bench/batch_plots.py [--before /work/main] [--jobs 2] [--rounds 5] [--full] [--figures]

The sweep is the issue's: ``missions/paper/fig5_serial.mission`` over 4 values of ``serial.k``
and 4 seeds (16 runs), 20 s kinematic. Each configuration is one ``python -m fctl batch`` in a
fresh process and a fresh folder (nothing reused), timed from the outside (wall time: start-up,
fork server, runs, results, gallery). (CPU time is no steadier here: on the shared 2-core
machine the same batch's CPU time varied by a third under the other processes' load.) A
configuration is a checkout (``--before``, e.g. the main branch, and this one), with or without
plots (``--no-plots``); ``--full`` adds this checkout's ``--plots full``. Rounds interleave the
configurations, in a rotated order; the table shows medians.

    share = (with - without) / with

the part of the sweep's wall time spent on plots: per-run figures (in the workers), aggregate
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
# Run as a script, this folder comes first on sys.path, and bench/logging.py would then shadow
# the standard library's logging (which lark imports) for --figures: the folder is dropped.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE / "bench"]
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
    done = subprocess.run([*cmd, *config.plots], env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if done.returncode not in (0, 1) or len(rows) != 16 or any(r["status"] == "failed" for r in rows):
        raise SystemExit(f"{config.label}: the batch failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
    return wall


def figure_costs(run_dir: Path, rounds: int) -> None:
    """CPU seconds of one run's full figures (``draw_run``) and its thumbnails, each drawn in a
    fresh fork of a process prepared like the batch's fork server (``fctl.batch.preload``),
    alternating; medians. This checkout only."""
    import fctl.batch.preload  # noqa: F401 - the fork server's imports, warm-up, frozen heap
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
    ap.add_argument("--jobs", type=int, nargs="+", default=[2])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--full", action="store_true", help="also time this checkout's --plots full")
    ap.add_argument("--figures", action="store_true", help="also time one run's full figures against its thumbnails")
    a = ap.parse_args()
    trees = [("before", a.before)] if str(a.before) not in ("", ".") else []
    trees.append(("after", HERE))
    configs = []
    for name, tree in trees:
        configs += [Config(f"{name} with plots", tree, ()), Config(f"{name} without", tree, ("--no-plots",))]
    if a.full:
        configs.append(Config("after --plots full", HERE, ("--plots", "full")))
    root = Path(tempfile.mkdtemp(prefix="fctl-bench-plots-"))
    times: dict[tuple[str, int], list[float]] = {}
    print(f"load average before: {os.getloadavg()[0]:.2f}", flush=True)
    for jobs in a.jobs:
        for c in configs[::2]:  # each checkout once, with plots: file caches warm, not timed
            run_once(c, jobs, root / f"warm-{jobs}-{c.label.replace(' ', '_')}")
        for k in range(a.rounds):
            order = configs[k % len(configs) :] + configs[: k % len(configs)]
            for c in order:
                out = root / f"{jobs}-{k}-{c.label.replace(' ', '_')}"
                times.setdefault((c.label, jobs), []).append(run_once(c, jobs, out))
            print(f"jobs {jobs} round {k + 1}/{a.rounds} done", file=sys.stderr, flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(f"sweep: {MISSION.relative_to(HERE)} {' '.join(SWEEP)} --dynamics kinematic; "
          f"median of {a.rounds} interleaved rounds\n")  # fmt: skip
    print("| checkout | jobs | without plots, s | with plots, s | plots' share |")
    print("|---|---|---|---|---|")

    def med(label: str, jobs: int) -> float:
        return statistics.median(times[(label, jobs)])

    for jobs in a.jobs:
        for name, _ in trees:
            without, with_ = med(f"{name} without", jobs), med(f"{name} with plots", jobs)
            print(f"| {name} | {jobs} | {without:.2f} | {with_:.2f} | {(with_ - without) / with_:.0%} |")
        if a.full:
            without, full = med("after without", jobs), med("after --plots full", jobs)
            print(f"| after, --plots full | {jobs} | {without:.2f} | {full:.2f} | {(full - without) / full:.0%} |")
    if a.figures:
        run_dir = sorted((root / f"{a.jobs[0]}-0-after_without").glob("*/*/"))[0]
        figure_costs(run_dir, max(a.rounds, 5))
    print("\nevery round, s: " + "; ".join(f"{k[0]} (jobs {k[1]}): " + " ".join(f"{t:.1f}" for t in v) for k, v in times.items()))


if __name__ == "__main__":
    main()
