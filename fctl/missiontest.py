"""``fctl test``: run every mission under the given paths and report expectations like a test runner."""

from __future__ import annotations

import hashlib
import sys
import time
from collections import Counter
from pathlib import Path

from fctl.paths import child_folder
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
    from fctl.outdir import claim

    try:
        missions = find_missions(paths)
    except FileNotFoundError as err:
        sys.stderr.write(f"{err}: error: no such mission file or folder\n")
        return EXIT_USAGE
    folders = test_folders(missions, out_root)
    with claim(out_root):
        return _run_all(missions, folders, dynamics)


def test_folders(missions: list[Path], out_root: Path) -> list[Path]:
    """The run folder of each mission under ``out_root``: its last path parts, made safe and
    unique (``a/b_c/x`` and ``a_b/c/x`` both read ``a_b_c_x``; those get a hash each)."""
    names = [_folder_name(m) for m in missions]
    count = Counter(names)
    unique = [
        f"{n}~{hashlib.sha256(str(m.resolve()).encode()).hexdigest()[:8]}" if count[n] > 1 else n
        for n, m in zip(names, missions, strict=True)
    ]
    return [child_folder(out_root, n) for n in unique]


def _folder_name(mission: Path) -> str:
    # Only real names: the root of an absolute path ("/"), "." and ".." are not folder names.
    parts = [p for p in mission.with_suffix("").parts if p not in (mission.anchor, ".", "..")]
    return "_".join(parts[-3:])


def _run_all(missions: list[Path], folders: list[Path], dynamics: str | None) -> int:
    passed = failed = 0
    start = time.perf_counter()
    for m, out in zip(missions, folders, strict=True):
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
            if outcome.interrupted:
                # The interrupt (or a full disk) was meant for the whole command, not one mission.
                print("stopped: the remaining missions were not run")
                return EXIT_FAILED
    wall = time.perf_counter() - start
    print(f"{passed} passed, {failed} failed in {wall:.1f}s")
    return EXIT_OK if failed == 0 else EXIT_FAILED
