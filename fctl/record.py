"""The run directory: streaming writers that never leave a half-written file behind.

Every file is written under a temporary name (``.part``) and renamed into place, so a reader
sees either nothing or a complete file. ``trajectory.csv`` and ``events.jsonl`` are streamed
(memory does not grow with the mission's length); on an interrupt ``close`` still renames what
was written, whole rows only, and ``summary.json`` says ``"complete": false``.

Floats are written with ``repr``, the shortest text that reads back to the same double, so a
trajectory file is a bit-exact record of the run.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

TRAJECTORY_COLUMNS = (
    "t",
    "robot",
    "target",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "mode",
    "d",
    "beta",
    "gamma",
    "d_meas",
    "beta_meas",
    "lost",
    "d0",
    "beta0",
    "obstacle",
)


def write_atomic(path: Path, text: str) -> None:
    """Write a whole file under a temporary name, then rename it into place."""
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    write_atomic(path, json.dumps(_jsonable(data), indent=2, sort_keys=True, allow_nan=False) + "\n")


def _jsonable(value: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


class StreamingFile:
    """A text file streamed under ``name.part`` and renamed on ``close``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.tmp = path.with_name(path.name + ".part")
        self.fh: IO[str] | None = open(self.tmp, "w", encoding="utf-8", newline="\n")

    def write(self, text: str) -> None:
        assert self.fh is not None
        self.fh.write(text)

    def close(self) -> None:
        if self.fh is None:
            return
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.fh.close()
        self.fh = None
        os.replace(self.tmp, self.path)


class RunWriter:
    """Writes trajectory rows, events and the final files of one run into ``out_dir``."""

    def __init__(self, out_dir: Path, mode_names: Sequence[str], targets: Sequence[int]) -> None:
        self.out_dir = out_dir
        out_dir.mkdir(parents=True, exist_ok=True)
        # A new run replaces the outputs of an earlier one in the same folder: left in place, an
        # old complete summary would sit beside the new run's partial files if this one died.
        for name in ("trajectory.csv", "events.jsonl", "summary.json", "scene.json"):
            (out_dir / name).unlink(missing_ok=True)
        self.modes = list(mode_names)
        self.ids = np.arange(1, len(targets) + 1)
        self.target_ids = np.array([t + 1 if t >= 0 else 0 for t in targets])
        self.trajectory = StreamingFile(out_dir / "trajectory.csv")
        self.trajectory.write(",".join(TRAJECTORY_COLUMNS) + "\n")
        self.events = StreamingFile(out_dir / "events.jsonl")

    def rows(self, t: float, cols: Mapping[str, np.ndarray], mode: np.ndarray) -> None:
        """One row per robot; ``cols`` holds every numeric column but t, robot, target, mode."""
        n = len(self.ids)
        names = [self.modes[m] for m in mode.tolist()]
        before = [cols[c].tolist() for c in ("x", "y", "theta", "v", "omega")]
        after = [
            cols[c].tolist()
            for c in ("d", "beta", "gamma", "d_meas", "beta_meas", "lost", "d0", "beta0", "obstacle")
        ]
        ts = repr(float(t))
        ids = self.ids.tolist()
        tg = self.target_ids.tolist()
        lines = []
        for i in range(n):
            head = f"{ts},{ids[i]},{tg[i]},"
            a = ",".join(repr(c[i]) for c in before)
            b = ",".join(repr(c[i]) for c in after)
            lines.append(f"{head}{a},{names[i]},{b}\n")
        self.trajectory.write("".join(lines))

    def event(self, record: Mapping[str, Any]) -> None:
        self.events.write(json.dumps(_jsonable(record), sort_keys=True, allow_nan=False) + "\n")

    def close(self) -> None:
        self.trajectory.close()
        self.events.close()

    def finish(self, summary: Mapping[str, Any], scene: Mapping[str, Any]) -> None:
        self.close()
        write_json(self.out_dir / "scene.json", scene)
        write_json(self.out_dir / "summary.json", summary)
