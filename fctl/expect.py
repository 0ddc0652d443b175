"""Expectations a mission states about its run, and their verdict on a run directory.

A mission with ``expect`` clauses is a test: after the run, ``evaluate`` reads the run
directory (``trajectory.csv`` or ``trajectory.parquet``, ``events.jsonl``, ``summary.json``; see
docs/architecture.md)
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

The formation families' measures (``fctl.results.families``; a run with links, scene.json's
``links`` record, else the clause fails saying so):
  displacement_error     |e_i| of every robot (``of robot N``: one), e = p - c - mean(p - c);
                         a decay fits the team's ||E||_F
  laplacian_mode         ||V_K V_K^T E||_F of the K-th distinct Laplacian eigenvalue (``index``)
  distance_error         ||p_a - p_b| - d_ab| of every link; a decay fits the RMS over links
  bearing_error          |g_ab - g*_ab| of every link; a decay fits the RMS over links
  centroid_drift         |pbar(t) - pbar(t0)|
  scale_change           s(t) - s(t0), s the RMS distance to the centroid

A bound may be a function of t (``Bound.fn``, a ``fctl.scenario.timefn`` tree, the expressions
of leader references): each sample is compared with its value at the sample's time. ``==``
holds within ``tolerance`` (absolute, or a fraction of |value| when ``relative``); without
one, within 1e-9.

``Decay`` fits log(error) = c - lambda t by least squares to the logged samples in
[start, end], separately for each robot in scope, and compares each fitted lambda with the
stated rate. Every sample of the window is used, none is dropped: a window that reaches the
error's floor (the level where discretisation, latency or a bias stops the decay) fits a lower
rate, so end the window before the floor; the detail reports the error at both ends. A sample
of exactly 0 (no logarithm) fails the clause.

Windows past the end: a clause whose time window ends (``over .. T2``, ``mode X at T``) or starts
(``after T``) after the last logged tick, as on a run shortened by ``--duration``, is *not
evaluated*: ``ExpectationResult.status`` is "not_evaluated", ``passed`` is None.

Typical use::

    results = evaluate(compiled.expectations, Path("runs/fig7"))
    failed = [r for r in results if r.status == "failed"]
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np

from fctl.dsl.expectations import Bound, Complete, Decay, Expectation, ModeAt
from fctl.errors import ConfigError
from fctl.graph.theory import TheoryError, desired_positions, laplacian_modes
from fctl.metrics import rms
from fctl.results import RunData, families, min_robot_distance, open_run, position_error
from fctl.scenario import timefn
from fctl.scenario.links import Links

_T = TypeVar("_T")

# A per-link measure is a (ticks, links) array, with temporaries of twice that: bounded so that
# a run of a large graph (fctl.scenario.links.MAX_LINKS) cannot ask for gigabytes.
MAX_LINK_SAMPLES = 20_000_000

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


Status = Literal["passed", "failed", "not_evaluated"]


@dataclass(frozen=True)
class ExpectationResult:
    """One verdict; ``passed`` is None when the clause was not evaluated (its window lies past
    the end of the run)."""

    name: str
    passed: bool | None
    detail: str

    @property
    def status(self) -> Status:
        if self.passed is None:
            return "not_evaluated"
        return "passed" if self.passed else "failed"


class _Missing(Exception):
    """A run file an expectation needs is absent or unreadable."""


def evaluate(expectations: Iterable[Expectation], run_dir: Path) -> list[ExpectationResult]:
    """The verdict on each expectation, in order."""
    run = _Run(open_run(Path(run_dir)))
    out = []
    for e in expectations:
        passed: bool | None
        try:
            beyond = _past_the_end(e, run)
            if beyond is not None:
                passed, detail = None, beyond
            else:
                ok, detail = _judge(e, run)
                passed = bool(ok)
        except _Missing as err:
            passed, detail = False, str(err)
        out.append(ExpectationResult(e.name, passed, detail))
    return out


# A window ending within this of the last logged tick is inside the run (float times).
_TIME_SLACK = 1e-6


def _past_the_end(e: Expectation, run: _Run) -> str | None:
    """Why ``e`` cannot be judged on this run (its window lies past the last logged tick)."""
    if isinstance(e, Complete):
        return None
    if isinstance(e, ModeAt):
        when = e.t
    elif isinstance(e, Decay):
        when = e.end
    elif e.until is not None:
        when = e.until
    elif e.after > 0:
        when = e.after
    else:
        return None
    end = run.end_time()
    if end is None or when <= end + _TIME_SLACK:
        return None
    return f"not evaluated: the clause is about t = {when:g} s, the run ends at t = {end:g} s"


def _judge(e: Expectation, run: _Run) -> tuple[bool, str]:
    if isinstance(e, Complete):
        complete = bool(run.summary().get("complete", False))
        return complete, "the run completed" if complete else "the run stopped before its duration"
    if isinstance(e, ModeAt):
        return _mode_at(e, run)
    if isinstance(e, Decay):
        return _decay(e, run)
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
        d = run.min_distance(e.robot, e.after, e.until)
        if d is None:
            # One robot has no distance to keep: an expectation about it says nothing.
            return False, f"vacuous: fewer than two robots{_scope(e)}"
        return _OPS[e.op](d, e.value), f"min distance {d:.4g} m{_scope(e)}"
    if e.metric in _FAMILY:
        measure = run.family(e.metric, e.index, e.robot, team=False)
        what, unit = _FAMILY[e.metric]
        return _compare_samples(e, measure.samples(e.after, e.until), what, unit, measure.label)
    if e.metric == "error":
        return _compare_samples(e, run.errors(e.robot, e.after, e.until), "error", "m")
    if e.metric == "rms_error":
        err = run.errors(e.robot, e.after, e.until)[0]
        if not np.isfinite(err).any():
            return False, f"no follower samples{_scope(e)}"
        value = rms(err)
        return _OPS[e.op](value, e.value), f"RMS error {value:.4g} m{_scope(e)}"
    raise ValueError(f"unknown metric {e.metric!r}")  # an Expectation built wrongly in code


def _scope(e: Bound) -> str:
    text = f" of robot {e.robot}" if e.robot is not None else ""
    if e.until is not None:
        return text + f" over {e.after:g}..{e.until:g} s"
    return text + (f" after {e.after:g} s" if e.after > 0 else "")


def _decay(e: Decay, run: _Run) -> tuple[bool, str]:
    """Fit each robot's (or the team's, or a mode's) log(metric) over the window; every
    fitted rate must be within tolerance."""
    label: Callable[[int], str]
    if e.metric in _FAMILY:
        measure = run.family(e.metric, e.index, e.robot, team=True)
        values, times, robots = measure.samples(e.start, e.end)
        label, (what, unit) = measure.label, _FAMILY[e.metric]
    else:
        values, times, robots = run.errors(e.robot, e.start, e.end)
        label, what, unit = _robot_label, "error", "m"
    allowed = e.tolerance * abs(e.rate) if e.relative else e.tolerance
    fits: list[str] = []
    passed = True
    ids = sorted({int(r) for r in robots[np.isfinite(values)]})
    if not ids:
        return False, f"no {what} samples over {e.start:g}..{e.end:g} s"
    for rid in ids:
        mine = (robots == rid) & np.isfinite(values)
        t, err = times[mine], values[mine]
        if t.size < 3:
            return False, f"{label(rid)}: {t.size} samples over {e.start:g}..{e.end:g} s, a fit needs 3"
        if np.any(err <= 0.0):
            at = float(t[np.argmax(err <= 0.0)])
            return False, f"{label(rid)}: the {what} is 0 at t={at:.4g} s (no logarithm); end the window earlier"
        slope = float(np.polyfit(t, np.log(err), 1)[0])
        rate = -slope
        ok = abs(rate - e.rate) <= allowed
        passed &= ok
        fits.append(
            f"{label(rid)} {rate:.5g}/s{'' if ok else ' (off)'} "
            f"[{what} {float(err[0]):.3g} -> {float(err[-1]):.3g}{_unit(unit)}]"
        )
    bound = f"{e.rate:.5g} +- {allowed:.3g}/s"
    return passed, f"fitted rate over {e.start:g}..{e.end:g} s: {'; '.join(fits)}; expected {bound}"


def _robot_label(rid: int) -> str:
    return f"robot {rid}"


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def _compare_samples(
    e: Bound,
    samples: tuple[np.ndarray, np.ndarray, np.ndarray],
    what: str,
    unit: str,
    label: Callable[[int], str] = _robot_label,
) -> tuple[bool, str]:
    """Every sample must satisfy the bound; the detail names the worst one."""
    values, times, robots = samples
    finite = np.isfinite(values)
    values, times, robots = values[finite], times[finite], robots[finite]
    if values.size == 0:
        return False, f"no {what} samples{_scope(e)}"
    bound = np.broadcast_to(
        np.asarray(timefn.evaluate(e.fn, times) if e.fn is not None else e.value, dtype=float),
        values.shape,
    )
    # The worst sample decides: the largest margin above the bound for "<", below it for ">",
    # the largest distance beyond the tolerance for "==".
    if e.op in ("<", "<="):
        k = int(np.argmax(values - bound))
    elif e.op in (">", ">="):
        k = int(np.argmin(values - bound))
    else:
        allowed = e.tolerance * np.abs(bound) if e.relative else np.full(values.shape, e.tolerance)
        allowed = np.maximum(allowed, _EQ_TOLERANCE)
        k = int(np.argmax(np.abs(values - bound) - allowed))
    worst, limit = float(values[k]), float(bound[k])
    if e.op == "==":
        passed = abs(worst - limit) <= max(
            e.tolerance * abs(limit) if e.relative else e.tolerance, _EQ_TOLERANCE
        )
    else:
        passed = _OPS[e.op](worst, limit)
    against = f", bound {limit:.4g}{_unit(unit)}" if e.fn is not None or e.op == "==" else ""
    detail = (
        f"worst {what} {worst:.4g}{_unit(unit)} ({label(int(robots[k]))} at t={float(times[k]):.4g} s"
        f"{against}){_scope(e)}"
    )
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


# The formation families' measures (fctl.results.families): what a detail calls each, its unit.
_FAMILY = {
    "displacement_error": ("displacement error", "m"),
    "distance_error": ("distance error", "m"),
    "bearing_error": ("bearing error", ""),
    "centroid_drift": ("centroid drift", "m"),
    "scale_change": ("scale change", "m"),
    "laplacian_mode": ("Laplacian mode", "m"),
}


@dataclass(frozen=True)
class _Measure:
    """A family measure over the run: (T, C) ``values`` at the run's times, column c named
    by ``names[c]`` (a robot, a link, the team, a mode)."""

    t: np.ndarray
    values: np.ndarray
    names: tuple[str, ...]

    def label(self, column: int) -> str:
        return self.names[column]

    def samples(self, start: float, until: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every sample from ``start`` (to ``until``), row-major, with its column index."""
        keep = self.t >= start - 1e-9
        if until is not None:
            keep &= self.t <= until + 1e-9
        values = self.values[keep]
        times = np.broadcast_to(self.t[keep][:, None], values.shape)
        columns = np.broadcast_to(np.arange(values.shape[1])[None, :], values.shape)
        return values.ravel(), times.ravel(), columns.ravel().astype(float)


def _family_measure(
    data: RunData, links: Links, metric: str, index: int | None, robot: int | None, team: bool
) -> _Measure:
    """``metric`` over the run: per robot (displacement error; the team's norm when ``team``,
    as a decay fits), per link (distance, bearing error; their RMS over the links when
    ``team``), or one number a tick (a Laplacian mode, the centroid drift, the scale change)."""
    n = data.n_robots
    columns = [data.column_of(i + 1) for i in range(n)]
    p = families.stacked(data.x[:, columns], data.y[:, columns])
    t = data.t
    if metric == "centroid_drift":
        return _Measure(t, families.centroid_drift(p)[:, None], ("the team",))
    if metric == "scale_change":
        return _Measure(t, families.scale_change(p)[:, None], ("the team",))
    if metric in ("distance_error", "bearing_error"):
        if len(t) * len(links.links) > MAX_LINK_SAMPLES:
            raise _Missing(
                f"{len(t)} samples x {len(links.links)} links is more than {MAX_LINK_SAMPLES:,} per-link values: "
                "not evaluated (a per-link measure of a graph this large; bound the displacement error or a Laplacian mode)"
            )
        per_link = np.abs(families.distance_error(p, links)) if metric == "distance_error" else families.bearing_error(p, links)
        if team:
            return _Measure(t, families.link_rms(per_link)[:, None], ("RMS over the links",))
        return _Measure(t, per_link, tuple(f"link {a + 1}-{b + 1}" for a, b in links.pairs()))
    e = families.displacement_error(p, desired_positions(links, n))
    if metric == "laplacian_mode":
        modes = laplacian_modes(links, n)
        if index is None or not 1 <= index <= len(modes):
            raise _Missing(f"the graph's Laplacian has {len(modes)} distinct eigenvalues: no mode {index}")
        norms = families.mode_norms(e, [modes[index - 1]])
        return _Measure(t, norms, (f"mode {index} (eigenvalue {modes[index - 1].eigenvalue:.4g})",))
    if robot is not None:
        col = robot - 1
        return _Measure(t, families.robot_norms(e)[:, col : col + 1], (f"robot {robot}",))
    if team:
        return _Measure(t, families.team_norm(e)[:, None], ("the team",))
    return _Measure(t, families.robot_norms(e), tuple(f"robot {i + 1}" for i in range(n)))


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

    def end_time(self) -> float | None:
        """The time of the last logged tick (None: nothing logged)."""
        t = self._read(lambda: self.data.t)
        return float(t[-1]) if t.size else None

    def _rows(
        self, robot: int | None, after: float, followers: bool, until: float | None = None
    ) -> np.ndarray:
        """(T, N) the samples in scope: rows present from ``after`` on (to ``until``), of one
        robot or of every robot (every follower with ``followers``)."""
        data = self.data
        keep = self._read(lambda: data.present) & (data.t >= after - 1e-9)[:, None]
        if until is not None:
            keep &= (data.t <= until + 1e-9)[:, None]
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

    def family(self, metric: str, index: int | None, robot: int | None, *, team: bool) -> _Measure:
        """A formation family's measure; a run without links fails the clause, named."""
        self._require(self.data.trajectory_path.name)
        record = self._read(lambda: self.data.links)
        if record is None:
            raise _Missing(
                f"this run has no links (its scene.json has no 'links' record): "
                f"the {_FAMILY[metric][0]} is a measure of a mission with links"
            )
        if robot is not None and not 1 <= robot <= self.data.n_robots:
            raise _Missing(f"robot {robot} is not in this run ({self.data.n_robots} robots)")
        try:
            return self._read(lambda: _family_measure(self.data, record.links, metric, index, robot, team))
        except TheoryError as err:
            raise _Missing(str(err)) from None

    def errors(
        self, robot: int | None, after: float, until: float | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keep = self._rows(robot, after, followers=True, until=until)
        data = self.data
        return self._samples(position_error(data.d, data.beta, data.d0, data.beta0), keep)

    def min_distance(
        self, robot: int | None, after: float, until: float | None = None
    ) -> float | None:
        keep = self._rows(None, after, followers=False, until=until)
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


