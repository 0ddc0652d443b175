"""``fctl test``: run every mission under the given paths and report expectations like a
test runner."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fctl.cli.status import EXIT_FAILED, EXIT_OK, EXIT_USAGE


def cmd_test(a: argparse.Namespace) -> int:
    return run_tests(a.paths, a.out, a.dynamics)


def run_tests(paths: list[Path], out_root: Path, dynamics: str | None = None) -> int:
    from fctl.missiontest import find_missions, test_folders
    from fctl.outdir import claim

    try:
        missions = find_missions(paths)
    except FileNotFoundError as error:
        sys.stderr.write(f"{error}: error: no such mission file or folder\n")
        return EXIT_USAGE
    folders = test_folders(missions, out_root)
    with claim(out_root):
        return _report(missions, folders, dynamics)


def _report(missions: list[Path], folders: list[Path], dynamics: str | None) -> int:
    from fctl.missiontest import run_missions

    passed = failed = 0
    start = time.perf_counter()
    for m, outcome in run_missions(missions, folders, dynamics):
        if outcome.ok:
            passed += 1
            n = len(outcome.summary.get("expectations", []))
            print(f"PASS  {m}  ({n} expectations)")
        else:
            failed += 1
            print(f"FAIL  {m}")
            for line in (outcome.message or outcome.kind).split("; "):
                print(f"      {line}")
            if outcome.interrupted:
                # The interrupt (or a full disk) was meant for the whole command, not one mission.
                print("stopped: the remaining missions were not run")
                return EXIT_FAILED
    wall = time.perf_counter() - start
    print(f"{passed} passed, {failed} failed in {wall:.1f}s")
    return EXIT_OK if failed == 0 else EXIT_FAILED
