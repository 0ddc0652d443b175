"""``fctl batch``: plan the sweep, run it, report; the arguments are declared in ``fctl.cli.parser``.

Exit status: 0 every run ok; 1 a run failed or an expectation failed (each named on stderr,
every one in results.csv); 2 a usage or mission-path error.
"""

from __future__ import annotations

import argparse
import sys

from fctl.batch.plan import parse_seeds, parse_sweeps, plan_batch
from fctl.batch.scheduler import BatchInterrupted, run_batch
from fctl.cli.status import EXIT_FAILED, EXIT_OK, EXIT_USAGE


class _Bar:
    """``fctl.progress.ProgressBar`` with the batch's counts in its label."""

    def __init__(self, enabled: bool | None) -> None:
        from fctl.progress import ProgressBar

        self.bar = ProgressBar("batch", enabled=enabled)

    def __call__(self, done: int, failed: int, total: int) -> None:
        self.bar.label = f"batch {done}/{total} runs, {failed} failed"
        self.bar(done, total)

    def close(self) -> None:
        self.bar.close()


def cmd_batch(a: argparse.Namespace) -> int:
    from fctl.missiontest import find_missions

    try:
        missions = find_missions(list(a.missions))
    except FileNotFoundError as err:
        sys.stderr.write(f"{err}: error: no such mission file or folder\n")
        return EXIT_USAGE
    if not missions:
        sys.stderr.write(
            "fctl batch: error: no .mission files in " + ", ".join(map(str, a.missions)) + "\n"
        )
        return EXIT_USAGE
    from fctl.batch.plots import DEFAULT_METRICS, check_metrics
    from fctl.errors import ParameterError
    from fctl.metrics import Window
    from fctl.plot.kinds import plot_mode

    plots = getattr(a, "plots", None)
    if a.no_plots and plots not in (None, "none"):
        raise ParameterError("--no-plots", f"conflicts with --plots {plots}; give one of them")
    mode = plot_mode("none" if a.no_plots else plots or "thumbs")
    metrics = check_metrics(a.metrics or DEFAULT_METRICS)
    after = getattr(a, "window_after", None)
    tolerance = getattr(a, "settle_tolerance", 0.05)
    if after is not None and not after >= 0:
        raise ParameterError("--window-after", f"must be a time >= 0 s, got {after}")
    if not tolerance > 0:
        raise ParameterError("--settle-tolerance", f"must be positive, got {tolerance}")
    specs = plan_batch(
        missions,
        parse_sweeps(a.sweeps),
        parse_seeds(a.seeds) if a.seeds is not None else None,
        dynamics=a.dynamics,
        duration=a.duration,
        plots=mode,
    )
    bar = _Bar(False if a.quiet else None)
    # SIGTERM (a CI timeout, a scheduler) stops the batch like Ctrl-C (fctl.cli installs the
    # handler): the runs in flight are stopped too, and a rerun resumes where this one stopped.
    try:
        result = run_batch(
            specs,
            a.out,
            backend=a.backend,
            jobs=a.jobs,
            address=a.address,
            retries=a.retries,
            timeout=getattr(a, "timeout", None),
            progress=bar,
            aggregate_plots=mode != "none",
            window=Window(after, tolerance),
            metrics=metrics,
            group=a.group,
        )
    except BatchInterrupted as stop:
        bar.close()
        sys.stderr.write(f"fctl batch: {stop}\n")
        return EXIT_FAILED
    except OSError as failure:  # a full disk: the file it could not write, not a traceback
        bar.close()
        where = failure.filename or a.out
        sys.stderr.write(f"{where}: error: cannot write the batch's results: {failure.strerror or failure}\n")
        return EXIT_FAILED
    finally:
        bar.close()
    # A reused run (attempts 0) was reported by the batch that ran it; results.csv keeps it.
    earlier = 0
    for record in result.records:
        if record.status != "ok":
            if record.attempts == 0:
                earlier += 1
                continue
            sys.stderr.write(f"{record.status}: {record.run_id}: {record.reason}\n")
    if earlier:
        sys.stderr.write(
            f"{earlier} run(s) reused from an earlier batch did not pass; see {result.results_csv}\n"
        )
    if not a.quiet:
        print(
            f"{len(result.records)} runs ({result.reused} reused): {result.count('ok')} ok, "
            f"{result.count('expectation_failed')} expectation failed, {result.count('failed')} failed "
            f"-> {result.results_csv}, {result.index_html}"
        )
    return EXIT_OK if result.count("ok") == len(result.records) else EXIT_FAILED
