"""The cost of writing one logged tick of trajectory.csv against the cost of the tick itself.

    python bench/log_cost.py [--robots 4,32,128,1000] [--repeats 5] [--before DIR]

For each N: runs the scene of ``bench/overhead.py`` (kinematic, every tick logged) once without
a run directory (the tick's CPU time, ``time.process_time``) and once with one, catching the
columns ``RunWriter.rows`` receives. Then, in the same process, writes those recorded ticks to
a file again with repr per value, a row at a time (the tests' oracle), or with ``--before``
the ``RunWriter.rows`` of another checkout's ``fctl/results/record.py`` (loaded from DIR beside
this checkout's fctl), and with this checkout's ``RunWriter.rows``, alternating, medians of
``--repeats``. Prints CPU ms per logged tick and each as a share of the tick. Also checks both
give the same bytes.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from overhead import TICKS, scenario, time_fctl  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "results"))
from test_record import reference_rows  # noqa: E402  (repr per value, a Python loop per row)

import fctl.results.record as record  # noqa: E402


def old_rows(writer: Any, t: float, cols: Any, mode: np.ndarray) -> None:
    """repr per value, a row at a time (the test's oracle), written out."""
    writer.trajectory.write(reference_rows(writer, t, cols, mode))


def record_ticks(n: int, ticks: int, tmp: Path) -> tuple[float, list[Any], Any]:
    """(CPU ms per tick without a run directory, the columns of every logged tick, writer args)."""
    (_, cpu), _ = time_fctl(scenario(n, "kinematic", ticks))
    caught: list[Any] = []
    args: list[Any] = []
    real = record.RunWriter.rows

    def catch(self: Any, t: float, cols: Any, mode: np.ndarray) -> None:
        caught.append((t, {k: np.array(v) for k, v in cols.items()}, np.array(mode)))
        if not args:
            args.append((list(self.modes), [int(g) - 1 for g in self.target_ids]))
        real(self, t, cols, mode)

    record.RunWriter.rows = catch  # type: ignore[method-assign]
    try:
        time_fctl(scenario(n, "kinematic", ticks), out_dir=tmp / "run")
    finally:
        record.RunWriter.rows = real  # type: ignore[method-assign]
    return cpu, caught, args[0]


def earlier_record(tree: Path) -> Any:
    """Another checkout's fctl/results/record.py as a module (its imports are this checkout's)."""
    spec = importlib.util.spec_from_file_location("earlier_record", tree / "fctl" / "results" / "record.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_all(kind: str, ticks: list[Any], args: Any, out: Path, before: Any = None) -> float:
    """CPU ms per logged tick of formatting and writing ``ticks``; the file is left in ``out``."""
    writer = (before if kind == "old" and before is not None else record).RunWriter(out, *args)
    start = time.process_time()
    for t, cols, mode in ticks:
        if kind == "old" and before is None:
            old_rows(writer, t, cols, mode)
        else:
            writer.rows(t, cols, mode)
    cpu = time.process_time() - start
    writer.close()
    return 1e3 * cpu / len(ticks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="4,32,128,1000")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--before", type=Path, help="a checkout whose RunWriter.rows is the 'before' column")
    a = parser.parse_args()
    before = earlier_record(a.before) if a.before else None
    print("| N | tick CPU ms | before: ms per logged tick | share | after: ms | share | speed-up |")
    print("|---|---|---|---|---|---|---|")
    for n in [int(s) for s in a.robots.split(",")]:
        with tempfile.TemporaryDirectory() as tmp:
            tick, ticks, args = record_ticks(n, TICKS.get(n, 30), Path(tmp))
            old, new = [], []
            for r in range(a.repeats):
                old.append(write_all("old", ticks, args, Path(tmp) / f"old{r}", before))
                new.append(write_all("new", ticks, args, Path(tmp) / f"new{r}"))
            same = (Path(tmp) / "old0" / "trajectory.csv").read_bytes() == (
                Path(tmp) / "new0" / "trajectory.csv"
            ).read_bytes()
            if not same:
                raise SystemExit(f"N={n}: the two formatters wrote different bytes")
            o, w = statistics.median(old), statistics.median(new)
            print(
                f"| {n} | {tick:.2f} | {o:.3f} | {100 * o / tick:.1f} % | {w:.3f} | "
                f"{100 * w / tick:.1f} % | {o / w:.2f}x |"
            )


if __name__ == "__main__":
    main()
