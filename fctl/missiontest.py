"""``fctl test``: run every mission under the given paths and report expectations like a test runner."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fctl.run import EXIT_FAILED, EXIT_OK, EXIT_USAGE, RunOptions, run_mission


def find_missions(paths: list[Path]) -> list[Path]:
    found: list[Path] = []
    for p in paths:
        if p.is_dir():
            found.extend(sorted(p.rglob("*.mission")))
        elif p.suffix == ".mission" and p.is_file():
            found.append(p)
        else:
            raise FileNotFoundError(str(p))
    return found


def run_tests(paths: list[Path], out_root: Path, dynamics: str | None = None) -> int:
    try:
        missions = find_missions(paths)
    except FileNotFoundError as err:
        sys.stderr.write(f"{err}: error: no such mission file or folder\n")
        return EXIT_USAGE
    passed = failed = 0
    start = time.perf_counter()
    for m in missions:
        rel = m.with_suffix("")
        out = out_root / "_".join(rel.parts[-3:])
        outcome = run_mission(m, RunOptions(out_dir=out, dynamics=dynamics, plots=False))
        if outcome.status == EXIT_OK:
            passed += 1
            n = len(outcome.summary.get("expectations", []))
            print(f"PASS  {m}  ({n} expectations)")
        else:
            failed += 1
            print(f"FAIL  {m}")
            for line in (outcome.message or f"exit status {outcome.status}").split("; "):
                print(f"      {line}")
    wall = time.perf_counter() - start
    print(f"{passed} passed, {failed} failed in {wall:.1f}s")
    return EXIT_OK if failed == 0 else EXIT_FAILED
