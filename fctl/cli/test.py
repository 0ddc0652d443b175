"""``fctl test``: run every mission under the given paths and report expectations like a
test runner."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fctl.cli.status import EXIT_FAILED, EXIT_OK, EXIT_USAGE


def cmd_test(a: argparse.Namespace) -> int:
    return run_tests(a.paths, a.out, a.dynamics, a.simulator, a.trajectory)


def run_tests(
    paths: list[Path], out_root: Path, dynamics: str | None = None, simulator: str | None = None, trajectory: str | None = None
) -> int:
    from fctl.missiontest import find_missions, test_folders
    from fctl.results.outdir import claim

    try:
        missions = find_missions(paths)
    except FileNotFoundError as error:
        sys.stderr.write(f"{error}: error: no such mission file or folder\n")
        return EXIT_USAGE
    folders = test_folders(missions, out_root)
    with claim(out_root):
        return _report(missions, folders, dynamics, simulator, trajectory)


def _report(missions: list[Path], folders: list[Path], dynamics: str | None, simulator: str | None, trajectory: str | None) -> int:
    from fctl.missiontest import run_missions

    passed = failed = unchecked = 0
    start = time.perf_counter()
    for m, outcome in run_missions(missions, folders, dynamics, simulator, trajectory):
        results = outcome.summary.get("expectations", [])
        skipped = [e for e in results if e.get("status") == "not_evaluated"]
        if outcome.ok and not results:
            # Nothing was checked: not a pass (a run that collided would read as one).
            unchecked += 1
            print(f"NONE  {m}  (no expectations: the run was not checked)")
        elif outcome.ok:
            passed += 1
            note = f", {len(skipped)} not evaluated" if skipped else ""
            print(f"PASS  {m}  ({len(results) - len(skipped)} expectations{note})")
        else:
            failed += 1
            print(f"FAIL  {m}")
            for line in (outcome.message or outcome.kind).split("; "):
                print(f"      {line}")
            if outcome.interrupted:
                # The interrupt (or a full disk) was meant for the whole command, not one mission.
                print("stopped: the remaining missions were not run")
                return EXIT_FAILED
        for e in skipped:
            print(f"      NOT EVALUATED  expect {e['name']}  ({e['detail']})")
        print_collisions(outcome.summary, results, "      ")
    wall = time.perf_counter() - start
    counts = f"{passed} passed, {failed} failed"
    if unchecked:
        counts += f", {unchecked} without expectations"
    print(f"{counts} in {wall:.1f}s")
    return EXIT_OK if failed == 0 else EXIT_FAILED


def print_collisions(summary: dict, results: list[dict], indent: str) -> None:
    """Collisions are always reported: a warning line when the run had any and no clause of
    the mission failed on them (``expect no collision`` fails and says so itself)."""
    n = summary.get("collisions")
    if not isinstance(n, int) or n == 0:
        return
    about = [e for e in results if e.get("name") in ("no collision", "no collisions")]
    if any(e.get("status") == "failed" for e in about):
        return
    print(f"{indent}warning: {n} collision{'s' if n != 1 else ''} in this run (events.jsonl)")
