"""Adversarial states, continued from tests/theory/test_numerics.py: what that module leaves out.

tests/theory/test_numerics.py checks the in-memory arrays of every adversarial case and parses
the run directory of one of them. This module adds: the run directory of every case (each number
in trajectory.csv, every line of events.jsonl and summary.json), with the saturating ``diffdrive``
profile as well as ``ideal``; a spike fault that drives the measured distance to zero; and the
parked leader under parallel tracking, which the paper says cannot be stabilised (the Remark after
Theorem 1) and which the run does not report.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import fctl
from fctl.dsl import compile_text
from fctl.geometry import body_frame_error
from fctl.scenario.spec import SensorFaults
from fctl.scenario.world import Box, World
from fctl.sim import named_profile
from fctl.sim.loop import Results

ARRAYS = (
    "t", "poses", "v", "omega", "d", "beta", "gamma",
    "d_meas", "beta_meas", "gamma_meas", "d0", "beta0",
)  # fmt: skip
INSIDE = World(name="inside", boxes=(Box(center=(-0.8, 0.0), size=(0.6, 0.6, 0.5)),))
NO_SIGHT = {"neighbour": {"line_of_sight": False}}
PARKED_TEAM = [(0.0, 0.0, 0.0), (0.1, -0.9, 0.2), (0.0, -1.6, -0.1)]

# name: (poses, terms, scenario options, event kinds that must be reported)
CASES: dict[
    str, tuple[list[tuple[float, float, float]], dict[str, Any], dict[str, Any], set[str]]
] = {
    "coincident-serial": (
        [(0, 0, 0), (0, 0, 0)],
        {"serial": {}},
        NO_SIGHT,
        {"numeric", "collision"},
    ),
    "coincident-serial-line-of-sight": (
        [(0, 0, 0), (0, 0, 0)],
        {"serial": {}},
        {},
        {"collision", "target_lost"},
    ),
    "coincident-parallel10": ([(0, 0, 0), (0, 0, 0)], {"parallel10": {}}, NO_SIGHT, {"collision"}),
    "serial-beta-plus-half-pi": ([(0, 0, 0), (0, -0.8, 0)], {"serial": {}}, {}, {"numeric"}),
    "serial-beta-minus-half-pi": ([(0, 0, 0), (0, 0.8, 0)], {"serial": {}}, {}, {"numeric"}),
    "inside-obstacle": (
        [(0, 0, 0), (-0.8, 0, 0)],
        {"serial": {}, "avoid": {}},
        {"world": INSIDE, "obstacle": {"rays": 16}},
        {"collision"},
    ),
    # A -2 m spike on a 0.8 m distance: the sensor reports d = 0, serial tracking's singular set.
    "spike-to-zero-distance": (
        [(0, 0, 0), (-0.8, 0, 0)],
        {"serial": {}},
        {"neighbour": {"faults": SensorFaults(spike_prob=0.2, spike_size=2.0)}},
        {"numeric"},
    ),
    "parallel-parked-leader": (PARKED_TEAM, {"parallel": {}}, {"reference": (0.0, 0.0)}, set()),
}


def _reject(token: str) -> float:
    raise AssertionError(f"non-standard JSON constant {token}")


def _read_run(out: Path) -> tuple[list[dict[str, str]], list[dict[str, Any]], dict[str, Any]]:
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    lines = (out / "events.jsonl").read_text().splitlines()
    events = [json.loads(line, parse_constant=_reject) for line in lines]
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_reject)
    return rows, events, summary


@pytest.mark.parametrize("profile", ["ideal", "diffdrive"], ids=["ideal", "diffdrive"])
@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_adversarial_run_directory_holds_only_finite_numbers_and_the_events(
    make_scenario: Callable[..., Any], tmp_path: Path, case: str, profile: str
) -> None:
    poses, terms, options, kinds = CASES[case]
    sc = make_scenario(poses, terms, duration=3.0, profile=profile, **options)
    r = fctl.simulate(sc, out_dir=tmp_path)
    for name in ARRAYS:
        assert np.all(np.isfinite(getattr(r, name))), name
    rows, events, summary = _read_run(tmp_path)
    assert summary["complete"] is True and summary["ticks"] == 61
    # Every cell but the mode name is a finite number ('nan' and 'inf' parse as floats).
    assert len(rows) == 61 * len(poses)
    for row in rows:
        for key, text in row.items():
            if key != "mode":
                assert math.isfinite(float(text)), (key, text)
    # The file says what the Results say, and reports the case's events. The writer turns a
    # non-finite float into null, so a null time or distance would be a hidden NaN.
    assert [(e["t"], e["robot"], e["kind"]) for e in events] == [
        (e["t"], e["robot"], e["kind"]) for e in r.events
    ]
    assert all(e["t"] is not None and e.get("distance", 0.0) is not None for e in events)
    assert kinds <= {e["kind"] for e in events}, {e["kind"] for e in events}
    if "collision" in kinds:
        assert summary["collisions"] >= 1
    # Saturated: the commands stay within the profile's limits.
    limits = named_profile(profile)
    assert np.abs(r.v).max() <= limits.v_max + 1e-9
    assert np.abs(r.omega).max() <= limits.omega_max + 1e-9


def _parked_run(
    make_scenario: Callable[..., Any], behaviour: str, omega: float = 0.0, duration: float = 30.0
) -> Results:
    return fctl.simulate(
        make_scenario(PARKED_TEAM, {behaviour: {}}, reference=(0.0, omega), duration=duration)
    )


def _final_error(r: Results) -> np.ndarray:
    ex, ey = body_frame_error(r.d[-1], r.beta[-1], r.d0[-1], r.beta0[-1])
    return np.hypot(ex, ey)[1:]


@pytest.mark.parametrize("behaviour", ["parallel", "parallel10"], ids=["eq7-8", "eq10"])
def test_parked_leader_under_parallel_tracking_stalls_off_its_set_point(
    make_scenario: Callable[..., Any], behaviour: str
) -> None:
    """What happens, pinned: the followers come to rest short of their set-points, finite."""
    r = _parked_run(make_scenario, behaviour)
    for name in ARRAYS:
        assert np.all(np.isfinite(getattr(r, name))), name
    # At rest (measured |v|, |omega| < 2e-6 at 30 s) ...
    assert np.abs(r.v[-1]).max() < 1e-4 and np.abs(r.omega[-1]).max() < 1e-4
    # ... with the error they started with or more (start 0.13 m and 0.10 m; measured at rest:
    # eq. (7)-(8) 0.17 m and 0.14 m, eq. (10) 0.10 m and 0.10 m).
    assert np.all(_final_error(r) > 0.05), _final_error(r)


@pytest.mark.parametrize(
    ("behaviour", "warning"),
    [("parallel", "needs a moving leader"), ("parallel10", "bounded away from 0")],
    ids=["eq7-8", "eq10"],
)
def test_parked_leader_under_parallel_tracking_is_warned_about_by_the_checker(
    behaviour: str, warning: str
) -> None:
    """A mission gets a warning before the run (fctl/dsl/check_modes.py)."""
    compiled = compile_text(f"robot ideal\nteam 3 line\nleader v=0 omega=0\n{behaviour}\n")
    assert any(warning in w.message for w in compiled.warnings), compiled.warnings


@pytest.mark.parametrize("behaviour", ["parallel", "parallel10"], ids=["eq7-8", "eq10"])
def test_parked_leader_under_parallel_tracking_is_reported_as_an_event(
    make_scenario: Callable[..., Any], behaviour: str
) -> None:
    r = _parked_run(make_scenario, behaviour)
    assert any(e["kind"] == "numeric" and e["robot"] > 1 for e in r.events), r.events


def test_leader_turning_in_place_is_stabilised_by_parallel_tracking(
    make_scenario: Callable[..., Any],
) -> None:
    """v = 0 alone is not the degenerate case: Theorem 1 needs only omega > 0."""
    r = _parked_run(make_scenario, "parallel", omega=0.1, duration=60.0)
    assert np.all(_final_error(r) < 0.005), _final_error(r)  # measured 0.0005 m


def test_leader_turning_in_place_draws_no_moving_leader_warning() -> None:
    compiled = compile_text("robot ideal\nteam 3 line\nleader v=0 omega=0.1\nparallel\n")
    assert not any("moving leader" in w.message for w in compiled.warnings), compiled.warnings
