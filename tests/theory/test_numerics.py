"""Adversarial states: no NaN or inf in commands, poses or logs; the run completes and says why.

Serial tracking, eq. (3), is singular at d = 0 and |beta| = pi/2 (fctl floors |cos beta| and d at
1e-3 and reports a ``numeric`` event); eq. (7)-(8) and (10) must cope with a parked leader;
robots may start on top of each other (kinematic bodies overlap; physics pushes them apart)
or inside an obstacle (``collision`` events).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from theory_support import FLOAT_RESULT_ARRAYS

import fctl
from fctl.scenario.world import Box, World

ARRAYS = FLOAT_RESULT_ARRAYS
INSIDE = World(name="inside", boxes=(Box(center=(-0.8, 0.0), size=(0.6, 0.6, 0.5)),))

# name: (poses, terms, scenario options, event kinds that must be reported)
CASES = {
    # Line of sight off: a zero-length sight ray sees nothing, which would hide d = 0 from the law.
    "coincident-serial": (
        [(0, 0, 0), (0, 0, 0)],
        {"serial": {}},
        {"neighbour": {"line_of_sight": False}},
        {"numeric", "collision"},
    ),
    "coincident-serial-line-of-sight": (
        [(0, 0, 0), (0, 0, 0)],
        {"serial": {}},
        {},
        {"collision", "target_lost"},
    ),
    "coincident-parallel": (
        [(0, 0, 0), (0, 0, 0)],
        {"parallel": {}},
        {"neighbour": {"line_of_sight": False}},
        {"collision"},
    ),
    "coincident-parallel10": (
        [(0, 0, 0), (0, 0, 0)],
        {"parallel10": {}},
        {"neighbour": {"line_of_sight": False}},
        {"collision"},
    ),
    "serial-beta-plus-half-pi": ([(0, 0, 0), (0, -0.8, 0)], {"serial": {}}, {}, {"numeric"}),
    "serial-beta-minus-half-pi": ([(0, 0, 0), (0, 0.8, 0)], {"serial": {}}, {}, {"numeric"}),
    "parallel-parked-leader": (
        [(0, 0, 0), (0.1, -0.9, 0.2), (0.0, -1.6, -0.1)],
        {"parallel": {}},
        {"reference": (0.0, 0.0)},
        set(),
    ),
    "parallel10-parked-leader": (
        [(0, 0, 0), (0.1, -0.9, 0.2), (0.0, -1.6, -0.1)],
        {"parallel10": {}},
        {"reference": (0.0, 0.0)},
        set(),
    ),
    "inside-obstacle": (
        [(0, 0, 0), (-0.8, 0, 0)],
        {"serial": {}, "avoid": {}},
        {"world": INSIDE, "obstacle": {"rays": 16}},
        {"collision"},
    ),
}


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
@pytest.mark.parametrize("case", list(CASES))
def test_adversarial_state_stays_finite_and_is_reported(make_scenario, case, dynamics):
    poses, terms, options, kinds = CASES[case]
    r = fctl.simulate(make_scenario(poses, terms, dynamics=dynamics, duration=3.0, **options))
    assert r.summary["complete"]
    assert len(r.t) == r.summary["ticks"] == 61
    for name in ARRAYS:
        assert np.all(np.isfinite(getattr(r, name))), name
    reported = {e["kind"] for e in r.events}
    assert kinds <= reported, reported
    if "collision" in kinds:
        assert r.summary["collisions"] >= 1
        if case == "inside-obstacle":
            assert any(e["kind"] == "collision" and e["with"] == "obstacle" for e in r.events)
    # The saturated singular commands stay within the profile's limits.
    assert np.abs(r.v).max() <= 1.0e3 and np.abs(r.omega).max() <= 1.0e3


def test_singular_run_writes_a_valid_run_directory(make_scenario, tmp_path):
    poses, terms, options, _ = CASES["coincident-serial"]
    fctl.simulate(make_scenario(poses, terms, duration=1.0, **options), out_dir=tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text(), parse_constant=_reject)
    assert summary["complete"] is True
    for line in (tmp_path / "events.jsonl").read_text().splitlines():
        json.loads(line, parse_constant=_reject)
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()[1:]
    values = [float(x) for row in rows for x in row.split(",") if _is_number(x)]
    assert values and all(math.isfinite(x) for x in values)


def _reject(token: str) -> float:
    raise AssertionError(f"non-standard JSON constant {token}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
