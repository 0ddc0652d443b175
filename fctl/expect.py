"""Expectations a mission states about its run, and their verdict on a run directory.

A mission with ``expect`` clauses is a test: after the run, ``evaluate`` reads the run
directory (``trajectory.csv``, ``events.jsonl``, ``summary.json``; see docs/architecture.md)
and gives one ``ExpectationResult`` per expectation. A missing or unreadable file fails the
expectations that need it, with the reason in ``detail``; ``evaluate`` does not raise for it.

Metrics of ``Bound``:
  error                  formation position error of each follower, |(d cos b, d sin b) -
                         (d0 cos b0, d0 sin b0)| from the true relative state and the active
                         set-point; every logged sample from ``after`` on must satisfy the bound
  rms_error              RMS of that error over every follower sample from ``after`` on
                         (``fctl.metrics.rms``; results.csv's ``error_rms_window``)
  min_distance           smallest centre-to-centre distance between two robots (from ``after``;
                         all pairs of each logged tick, so O(N^2) per tick)
  min_obstacle_distance  the run's smallest robot-obstacle distance (summary.json)
  lost, collisions, switches, zeno
                         number of target_lost, collision, transition, zeno events
                         (from ``after``; of robot N when given)

Typical use::

    results = evaluate(compiled.expectations, Path("runs/fig7"))
    failed = [r for r in results if not r.passed]
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from fctl.errors import ConfigError
from fctl.metrics import rms
from fctl.results import RunData, min_robot_distance, open_run, position_error

_T = TypeVar("_T")

_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
    "==": operator.eq,
}
# Counted in events.jsonl by these kinds.
_EVENT_KINDS = {
    "lost": "target_lost",
    "collisions": "collision",
    "switches": "transition",
    "zeno": "zeno",
}
_NOUNS = {
    "lost": "targets lost",
    "collisions": "collisions",
    "switches": "switches",
    "zeno": "Zeno reports",
}
# Logged floats compare equal within this (a bound "error == 0" on a run that holds it).
_EQ_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Bound:
    """``metric op value``: a count, or every sample of a signal, within a bound."""

    name: str
    metric: str
    op: str
    value: float
    robot: int | None = None  # 1-based id; None: every follower (error) or every robot
    after: float = 0.0
    where: str = ""  # path:line:col of the clause


@dataclass(frozen=True)
class ModeAt:
    """At time ``t`` every robot (or robot ``robot``) is in one of ``modes``."""

    name: str
    modes: tuple[str, ...]
    t: float
    robot: int | None = None
    where: str = ""


@dataclass(frozen=True)
class Complete:
    """The run reached its duration (summary.json ``complete``)."""

    name: str
    where: str = ""


Expectation = Bound | ModeAt | Complete


@dataclass(frozen=True)
class ExpectationResult:
    name: str
    passed: bool
    detail: str


class _Missing(Exception):
    """A run file an expectation needs is absent or unreadable."""


def evaluate(expectations: Iterable[Expectation], run_dir: Path) -> list[ExpectationResult]:
    """The verdict on each expectation, in order."""
    run = _Run(open_run(Path(run_dir)))
    out = []
    for e in expectations:
        try:
            passed, detail = _judge(e, run)
        except _Missing as err:
            passed, detail = False, str(err)
        out.append(ExpectationResult(e.name, bool(passed), detail))
    return out


def _judge(e: Expectation, run: _Run) -> tuple[bool, str]:
    if isinstance(e, Complete):
        complete = bool(run.summary().get("complete", False))
        return complete, "the run completed" if complete else "the run stopped before its duration"
    if isinstance(e, ModeAt):
        return _mode_at(e, run)
    if e.metric in _EVENT_KINDS:
        n = run.count(_EVENT_KINDS[e.metric], e.robot, e.after)
        where = _scope(e)
        return _OPS[e.op](n, e.value), f"{n} {_NOUNS[e.metric]}{where}"
    if e.metric == "min_obstacle_distance":
        summary = run.summary()
        value = summary.get("min_obstacle_distance")
        if "min_obstacle_distance" in summary and value is None:
            # null: no obstacle at all. The rays would only report their own range, so any
            # bound below it passed and any above failed; with nothing to measure, it fails.
            return False, "vacuous: the world has no obstacle to keep a distance from"
        if value is None:
            return _compare_samples(
                e,
                run.column("obstacle", e.robot, e.after, followers=False),
                "obstacle distance",
                "m",
            )
        return _OPS[e.op](float(value), e.value), f"min obstacle distance {float(value):.4g} m"
    if e.metric == "min_distance":
        d = run.min_distance(e.robot, e.after)
        if d is None:
            # One robot has no distance to keep: an expectation about it says nothing.
            return False, f"vacuous: fewer than two robots{_scope(e)}"
        return _OPS[e.op](d, e.value), f"min distance {d:.4g} m{_scope(e)}"
    if e.metric == "error":
        return _compare_samples(e, run.errors(e.robot, e.after), "error", "m")
    if e.metric == "rms_error":
        err = run.errors(e.robot, e.after)[0]
        if not np.isfinite(err).any():
            return False, f"no follower samples{_scope(e)}"
        value = rms(err)
        return _OPS[e.op](value, e.value), f"RMS error {value:.4g} m{_scope(e)}"
    raise ValueError(f"unknown metric {e.metric!r}")  # an Expectation built wrongly in code


def _scope(e: Bound) -> str:
    text = f" of robot {e.robot}" if e.robot is not None else ""
    return text + (f" after {e.after:g} s" if e.after > 0 else "")


def _compare_samples(
    e: Bound, samples: tuple[np.ndarray, np.ndarray, np.ndarray], what: str, unit: str
) -> tuple[bool, str]:
    """Every sample must satisfy the bound; the detail names the worst one."""
    values, times, robots = samples
    finite = np.isfinite(values)
    values, times, robots = values[finite], times[finite], robots[finite]
    if values.size == 0:
        return False, f"no {what} samples{_scope(e)}"
    if e.op in ("<", "<="):
        k = int(np.argmax(values))
    elif e.op in (">", ">="):
        k = int(np.argmin(values))
    else:
        k = int(np.argmax(np.abs(values - e.value)))
    worst = float(values[k])
    # The worst sample decides: the largest for "<", the smallest for ">", the farthest for "==".
    if e.op == "==":
        passed = abs(worst - e.value) <= _EQ_TOLERANCE
    else:
        passed = _OPS[e.op](worst, e.value)
    detail = f"worst {what} {worst:.4g} {unit} (robot {int(robots[k])} at t={float(times[k]):.4g} s){_scope(e)}"
    return passed, detail


def _mode_at(e: ModeAt, run: _Run) -> tuple[bool, str]:
    t, modes = run.modes_near(e.t, e.robot)
    if t is None:
        return False, f"no logged tick near t={e.t:g} s"
    wrong = {rid: m for rid, m in modes.items() if m not in e.modes}
    if not wrong:
        return True, f"at t={t:.4g} s in {', '.join(sorted(set(modes.values())))}"
    listing = ", ".join(f"robot {rid} in {m}" for rid, m in sorted(wrong.items())[:5])
    return False, f"at t={t:.4g} s {listing}"


class _Run:
    """The samples expectations look at, from one lazily read run directory: a file that is
    missing or damaged fails only the expectations that need it (``_Missing``, located)."""

    def __init__(self, data: RunData) -> None:
        self.data = data

    def summary(self) -> Mapping[str, Any]:
        self._require("summary.json")
        return self._read(lambda: self.data.summary)

    def count(self, kind: str, robot: int | None, after: float) -> int:
        # A run without events.jsonl is not one with no events: counting nothing would pass.
        self._require("events.jsonl")
        return self._read(lambda: self.data.count_events(kind, robot, after))

    def _require(self, name: str) -> None:
        path = self.data.path / name
        if not path.is_file() and not path.is_symlink():
            raise _Missing(f"cannot read {path}: no such file")

    def _read(self, get: Callable[[], _T]) -> _T:
        try:
            return get()
        except ConfigError as err:
            raise _Missing(f"cannot read {err}") from None

    def _rows(self, robot: int | None, after: float, followers: bool) -> np.ndarray:
        """(T, N) the samples in scope: rows present from ``after`` on, of one robot or of
        every robot (every follower with ``followers``)."""
        data = self.data
        keep = self._read(lambda: data.present) & (data.t >= after - 1e-9)[:, None]
        if robot is not None:
            keep &= (data.robots == robot)[None, :]
        elif followers:
            keep &= data.target > 0
        return keep

    def _samples(self, values: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Row-major over (tick, robot id): the order trajectory.csv's rows come in.
        times = np.broadcast_to(self.data.t[:, None], keep.shape)
        ids = np.broadcast_to(self.data.robots[None, :], keep.shape)
        return values[keep], times[keep], ids[keep].astype(float)

    def column(
        self, name: str, robot: int | None, after: float, *, followers: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keep = self._rows(robot, after, followers)
        return self._samples(getattr(self.data, name), keep)

    def errors(self, robot: int | None, after: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keep = self._rows(robot, after, followers=True)
        data = self.data
        return self._samples(position_error(data.d, data.beta, data.d0, data.beta0), keep)

    def min_distance(self, robot: int | None, after: float) -> float | None:
        keep = self._rows(None, after, followers=False)
        data = self.data
        return min_robot_distance(data.x, data.y, keep, data.robots, robot)

    def modes_near(self, when: float, robot: int | None) -> tuple[float | None, dict[int, str]]:
        data = self.data
        t = self._read(lambda: data.t)
        if t.size == 0:
            return None, {}
        k = int(np.argmin(np.abs(t - when)))
        keep = data.present[k]
        if robot is not None:
            keep &= data.robots == robot
        names = data.mode_names
        return float(t[k]), {
            int(i): names[c] for i, c in zip(data.robots[keep], data.mode[k][keep], strict=True)
        }


