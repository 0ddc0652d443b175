"""pytest plugin: ``pytest missions/`` collects every ``*.mission`` file as a test.

A mission passes when it compiles, runs to completion and meets all of its ``expect`` clauses.
Registered through the ``pytest11`` entry point, so it is active wherever fctl is installed;
it only collects files ending in ``.mission``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import pytest


def pytest_collect_file(parent: Any, file_path: Path) -> Any:
    if file_path.suffix == ".mission":
        return MissionFile.from_parent(parent, path=file_path)
    return None


class MissionFile(pytest.File):
    def collect(self) -> Any:
        yield MissionItem.from_parent(self, name=self.path.stem)


class MissionFailed(Exception):
    pass


class MissionItem(pytest.Item):
    def runtest(self) -> None:
        from fctl.run import RunOptions, run_mission

        with tempfile.TemporaryDirectory(prefix="fctl-mission-") as tmp:
            outcome = run_mission(self.path, RunOptions(out_dir=Path(tmp) / "run", plots=False))
        if not outcome.ok:
            raise MissionFailed(outcome.message or outcome.kind)

    def repr_failure(self, excinfo: Any, style: Any = None) -> str:
        if isinstance(excinfo.value, MissionFailed):
            return f"{self.path}: {excinfo.value}"
        return str(super().repr_failure(excinfo))

    def reportinfo(self) -> tuple[Path, int, str]:
        return self.path, 0, f"mission {self.name}"
