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

import csv
import json
import math
import operator
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fctl.metrics import rms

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
    run = _Run(Path(run_dir))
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
    """Lazy access to one run directory's files."""

    def __init__(self, run_dir: Path) -> None:
        self.dir = run_dir
        self._summary: dict[str, Any] | None = None
        self._events: list[dict[str, Any]] | None = None
        self._table: dict[str, np.ndarray] | None = None

    def summary(self) -> dict[str, Any]:
        if self._summary is None:
            path = self.dir / "summary.json"
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                raise _Missing(f"cannot read {path}: {err}") from None
            self._summary = data if isinstance(data, dict) else {}
        return self._summary

    def events(self) -> list[dict[str, Any]]:
        if self._events is None:
            path = self.dir / "events.jsonl"
            try:
                lines = path.read_text(encoding="utf-8").splitlines()
            except OSError as err:
                raise _Missing(f"cannot read {path}: {err}") from None
            events = []
            for line in lines:
                try:
                    record = json.loads(line)
                except ValueError:
                    continue  # a torn last line of an interrupted run
                if isinstance(record, dict):
                    events.append(record)
            self._events = events
        return self._events

    def count(self, kind: str, robot: int | None, after: float) -> int:
        return sum(
            1
            for ev in self.events()
            if ev.get("kind") == kind
            and float(ev.get("t", 0.0)) >= after
            and (robot is None or ev.get("robot") == robot)
        )

    def table(self) -> dict[str, np.ndarray]:
        if self._table is None:
            path = self.dir / "trajectory.csv"
            try:
                with open(path, newline="", encoding="utf-8") as fh:
                    reader = csv.reader(fh)
                    header = next(reader)
                    rows = [row for row in reader if len(row) == len(header)]
            except (OSError, StopIteration) as err:
                raise _Missing(f"cannot read {path}: {err or 'empty file'}") from None
            cols = list(zip(*rows, strict=True)) if rows else [()] * len(header)
            table: dict[str, np.ndarray] = {}
            for name, values in zip(header, cols, strict=True):
                if name == "mode":
                    table[name] = np.array(values, dtype=object)
                else:
                    table[name] = np.array([_float(v) for v in values], dtype=float)
            self._table = table
        return self._table

    def _get(self, name: str) -> np.ndarray:
        table = self.table()
        if name not in table:
            raise _Missing(f"trajectory.csv has no column {name!r}")
        return table[name]

    def _rows(self, robot: int | None, after: float, followers: bool) -> np.ndarray:
        t = self._get("t")
        keep = t >= after - 1e-9
        if robot is not None:
            keep &= self._get("robot") == robot
        elif followers:
            keep &= self._get("target") > 0
        return keep

    def column(
        self, name: str, robot: int | None, after: float, *, followers: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keep = self._rows(robot, after, followers)
        return self._get(name)[keep], self._get("t")[keep], self._get("robot")[keep]

    def errors(self, robot: int | None, after: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keep = self._rows(robot, after, followers=True)
        d, beta = self._get("d")[keep], self._get("beta")[keep]
        d0, beta0 = self._get("d0")[keep], self._get("beta0")[keep]
        err = np.hypot(d * np.cos(beta) - d0 * np.cos(beta0), d * np.sin(beta) - d0 * np.sin(beta0))
        return err, self._get("t")[keep], self._get("robot")[keep]

    def min_distance(self, robot: int | None, after: float) -> float | None:
        t, ids = self._get("t"), self._get("robot")
        x, y = self._get("x"), self._get("y")
        keep = t >= after - 1e-9
        t, ids, x, y = t[keep], ids[keep], x[keep], y[keep]
        best = math.inf
        # Rows come tick by tick; group them by time, one tick at a time (memory stays O(N^2)).
        ticks, starts = np.unique(t, return_index=True)
        bounds = list(starts) + [len(t)]
        for k in range(len(ticks)):
            lo, hi = bounds[k], bounds[k + 1]
            if hi - lo < 2:
                continue
            px, py, pid = x[lo:hi], y[lo:hi], ids[lo:hi]
            d = np.hypot(px[:, None] - px[None, :], py[:, None] - py[None, :])
            np.fill_diagonal(d, math.inf)
            if robot is not None:
                mine = pid == robot
                if not mine.any():
                    continue
                d = d[mine]
            best = min(best, float(d.min()))
        return None if math.isinf(best) else best

    def modes_near(self, when: float, robot: int | None) -> tuple[float | None, dict[int, str]]:
        t = self._get("t")
        if t.size == 0:
            return None, {}
        nearest = float(t[int(np.argmin(np.abs(t - when)))])
        keep = t == nearest
        if robot is not None:
            keep &= self._get("robot") == robot
        ids = self._get("robot")[keep]
        modes = self._get("mode")[keep]
        return nearest, {int(i): str(m) for i, m in zip(ids, modes, strict=True)}


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan
