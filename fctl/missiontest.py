"""Missions as tests: find the missions under some paths, give each its run folder, run them.

``fctl test`` (``fctl.cli.test``) reports the outcomes like a test runner.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

from fctl.run import RunOptions, RunOutcome, run_mission
from fctl.safe_names import child_folder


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


def run_missions(
    missions: list[Path],
    folders: list[Path],
    dynamics: str | None = None,
    simulator: str | None = None,
    trajectory: str | None = None,
) -> Iterator[tuple[Path, RunOutcome]]:
    """Run each mission into its folder (no plots), yielding its outcome as it ends; stops
    after an interrupted run (an interrupt, or a full disk, is meant for the whole command)."""
    for m, out in zip(missions, folders, strict=True):
        options = RunOptions(out_dir=out, dynamics=dynamics, simulator=simulator, trajectory=trajectory, plots=False)
        outcome = run_mission(m, options)
        yield m, outcome
        if outcome.interrupted:
            return
