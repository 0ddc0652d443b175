"""``fctl run``: one mission, its figures, optionally rendered frames or the GUI."""

from __future__ import annotations

import argparse

from fctl.cli.status import EXIT_USAGE, err, exit_status
from fctl.cli.test import print_collisions
from fctl.run import RunOptions


def cmd_run(a: argparse.Namespace) -> int:
    from fctl.progress import ProgressBar
    from fctl.run import run_mission

    gui = None
    if a.gui:
        from fctl.gui import display_available
        from fctl.sim.gui import GuiView

        if not display_available():
            err(
                "fctl run --gui: error: no display found (DISPLAY is not set); "
                "run without --gui, or use `fctl render RUN_DIR` for off-screen images"
            )
            return EXIT_USAGE
        gui = GuiView(a.speed)
    options = RunOptions(
        out_dir=a.out,
        overrides=tuple(a.overrides),
        seed=a.seed,
        dynamics=a.dynamics,
        duration=a.duration,
        simulator=a.simulator,
        plots=not a.no_plots,
        formats=tuple(a.formats or ("png",)),
        gui=gui,
        log_rays=a.log_rays,
        allow_large_output=a.allow_large_output,
        trajectory=a.trajectory,
        warn_output=a.warn_output,
    )
    bar = ProgressBar(a.mission.name, enabled=None if not a.quiet else False)
    try:
        outcome = run_mission(a.mission, options, progress=bar, announce=None if a.quiet else print, warn=None if a.quiet else err)
    finally:
        bar.close()
    if outcome.message:
        err(outcome.message)
    if outcome.kind == "usage_error":
        return exit_status(outcome)
    if a.render and outcome.out_dir is not None and not outcome.interrupted:
        from fctl.render import render_run

        render_run(outcome.out_dir, outcome.out_dir / "render")
    if not a.quiet and outcome.out_dir is not None:
        from fctl.results import bounds_warnings

        for line in bounds_warnings(outcome.out_dir):
            err(line)
        s = outcome.summary
        print(
            f"{a.mission}: {'complete' if s.get('complete') else 'INCOMPLETE'}, "
            f"{s.get('collisions', '?')} collisions, {s.get('lost_count', '?')} targets lost, "
            f"wall {s.get('wall_time', 0.0):.2f}s -> {outcome.out_dir}"
        )
        results = s.get("expectations", [])
        for e in results:
            verdict = {"not_evaluated": "NOT EVALUATED"}.get(
                e.get("status", ""), "PASS" if e["passed"] else "FAIL"
            )
            print(f"  {verdict}  expect {e['name']}  ({e['detail']})")
        if not results and outcome.kind == "ok":
            print("  no expectations: the run was not checked")
        print_collisions(s, results, "  ")
    return exit_status(outcome)
