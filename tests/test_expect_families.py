"""``expect`` clauses on the formation families' measures, compiled from mission text and
judged on a run directory written by hand: a ring of 6 whose displacement error is a sum of
two Laplacian modes, each decaying at its own rate; and the checker's refusals."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fctl.dsl import check_mission, compile_text, parse_mission
from fctl.errors import SourceError
from fctl.expect import evaluate
from fctl.graph.theory import laplacian_modes
from fctl.results.links import links_record
from fctl.scenario.links import Link, Links

COLUMNS = "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
RING = Links(
    tuple(Link(i, (i + 1) % 6) for i in range(6)),
    tuple((2 * math.cos(i * math.pi / 3), 2 * math.sin(i * math.pi / 3)) for i in range(6)),
)
TIMES = np.round(np.arange(0.0, 10.0 + 1e-9, 0.05), 10)
RATES = {2: 0.51, 3: 1.56}  # Laplacian mode -> the rate its part decays at
OFFSET = np.array([0.7, -0.4])  # where the formation sits: the error ignores it
MISSION = """mission ring
team at (2, 0), (1, 1.7), (-1, 1.7), (-2, 0), (-1, -1.7), (1, -1.7)
links ring
shape at (2, 0), (1, 1.732), (-1, 1.732), (-2, 0), (-1, -1.732), (1, -1.732)
duration 10s
serial d0=0.8
"""


def _positions() -> np.ndarray:
    modes = laplacian_modes(RING, 6)
    c = np.array(RING.shape)
    p = np.repeat((c + OFFSET)[None], len(TIMES), axis=0)
    for mode, rate in RATES.items():
        v = modes[mode - 1].basis[:, 0]
        p += 0.2 * np.exp(-rate * TIMES)[:, None, None] * np.stack([v, 0.5 * v], axis=1)[None]
    return p


def _write(directory: Path, links: Links | None) -> Path:
    p = _positions()
    rows = [COLUMNS]
    for k, t in enumerate(TIMES):
        for i in range(6):
            rows.append(f"{float(t)!r},{i + 1},0,{float(p[k, i, 0])!r},{float(p[k, i, 1])!r},0.0,0.0,0.0,consensus" + ",0.0" * 9)
    directory.mkdir()
    (directory / "trajectory.csv").write_text("\n".join(rows) + "\n")
    (directory / "events.jsonl").write_text("")
    (directory / "summary.json").write_text(json.dumps({"complete": True}))
    scene = {"name": "ring", "modes": ["consensus"]}
    if links is not None:
        scene["links"] = json.loads(json.dumps(links_record(links, True), allow_nan=False))
    (directory / "scene.json").write_text(json.dumps(scene))
    return directory


def _judge(clauses: str, run: Path) -> list[tuple[str | None, str]]:
    compiled = compile_text(MISSION + clauses, "ring.mission")
    return [(r.status, r.detail) for r in evaluate(compiled.expectations, run)]


@pytest.fixture
def run(tmp_path: Path) -> Path:
    return _write(tmp_path / "run", RING)


@pytest.mark.parametrize(
    ("clause", "status"),
    [
        ("expect laplacian mode 2 decays at rate 0.51 +- 0.1% over 0s..8s", "passed"),
        ("expect laplacian mode 3 decays at rate 1.56 +- 0.1% over 0s..8s", "passed"),
        ("expect laplacian mode 3 decays at rate 1.5 +- 1% over 0s..8s", "failed"),
        ("expect laplacian mode 4 < 1e-12", "passed"),
        ("expect laplacian mode 1 < 1e-12", "passed"),
        ("expect displacement error < 0.01 after 6s", "passed"),
        ("expect displacement error < 0.01 after 1s", "failed"),
        ("expect displacement error of robot 1 < 0.01 after 6s", "passed"),
        ("expect displacement error decays at rate 0.51 +- 2% over 5s..10s", "passed"),
        ("expect centroid drift < 1e-12", "passed"),
        ("expect scale change < 0.2", "passed"),
        ("expect laplacian mode 2 < 0.3*exp(-0.5*t)", "passed"),
        ("expect laplacian mode 2 decays at rate 0.51 +- 1% over 5s..12s", "not_evaluated"),
    ],
    ids=lambda v: v if v in ("passed", "failed", "not_evaluated") else v.split(" at ")[0].split(" <")[0],
)
def test_a_family_clause_is_judged_on_the_run(clause: str, status: str, run: Path) -> None:
    ((got, detail),) = _judge(clause, run)
    assert got == status, detail


def test_a_fitted_mode_names_its_eigenvalue(run: Path) -> None:
    ((_, detail),) = _judge("expect laplacian mode 3 decays at rate 1.56 +- 0.1% over 0s..8s", run)
    assert "mode 3 (eigenvalue 3) 1.56/s" in detail


def test_the_worst_link_is_named(run: Path) -> None:
    ((status, detail),) = _judge("expect distance error < 1e-3", run)
    assert status == "failed" and "(link " in detail and "at t=0 s" in detail


def test_a_mode_the_graph_does_not_have_fails_with_its_count(run: Path) -> None:
    ((status, detail),) = _judge("expect laplacian mode 5 < 1", run)
    assert status == "failed" and "4 distinct eigenvalues" in detail


def test_a_run_without_links_fails_a_family_clause_with_the_reason(tmp_path: Path) -> None:
    plain = _write(tmp_path / "plain", None)
    ((status, detail),) = _judge("expect bearing error < 0.01 after 5s", plain)
    assert status == "failed" and "this run has no links" in detail


@pytest.mark.parametrize(
    ("clause", "message"),
    [
        ("expect distance error of robot 2 < 0.1", "takes no 'of robot'"),
        ("expect centroid drift decays at rate 1 +- 1% over 1s..2s", "have a decay rate"),
        ("expect laplacian mode 0 < 0.1", "laplacian mode 0"),
        ("expect laplacian mode 7 < 0.1", "at most 6"),
        ("expect laplacian mode 2.5 < 0.1", "whole number"),
        ("expect bearing error < -1", "must be"),
    ],
    ids=["robot", "decay", "zero", "beyond", "fraction", "negative"],
)
def test_the_checker_refuses_a_malformed_family_clause(clause: str, message: str) -> None:
    errors = [d for d in check_mission(parse_mission(MISSION + clause, "t.mission")) if d.severity == "error"]
    assert any(message in d.message for d in errors), [d.message for d in errors]
    assert all(d.span is not None and d.span.line == 7 for d in errors)


def test_the_checker_refuses_a_family_clause_without_links() -> None:
    text = MISSION.replace("links ring\n", "").split("shape")[0] + "duration 10s\nserial d0=0.8\nexpect displacement error < 0.1"
    errors = [d for d in check_mission(parse_mission(text, "t.mission")) if d.severity == "error"]
    assert [(d.span.line if d.span else None) for d in errors] == [5]
    assert "has no links" in errors[0].message


def test_a_signed_scale_change_may_be_negative() -> None:
    diagnostics = check_mission(parse_mission(MISSION + "expect scale change > -0.01", "t.mission"))
    assert [d.message for d in diagnostics if d.severity == "error"] == []


def test_the_family_measures_reserve_no_words() -> None:
    # Their words are read as names, so a user's law or mode may still be called drift or scale.
    from fctl.dsl.parse import reserved_words

    assert not {"displacement", "bearing", "centroid", "drift", "scale", "change", "laplacian"} & reserved_words()
    compile_text(MISSION.replace("serial d0=0.8", "mode scale: serial d0=0.8") + "expect scale change > -1", "t.mission")


@pytest.mark.parametrize(
    ("clause", "message", "column"),
    [("expect centroid drfit < 1", "unknown measure 'centroid drfit' (did you mean centroid drift?)", 8), ("expect lapalcian mode 2 < 1", "unknown measure 'lapalcian mode'", 8)],
)
def test_a_misspelt_family_measure_is_a_located_error(clause: str, message: str, column: int) -> None:
    with pytest.raises(SourceError) as err:
        parse_mission(MISSION + clause, "t.mission")
    assert message in str(err.value)
    assert err.value.span is not None and (err.value.span.line, err.value.span.column) == (7, column)


def test_a_per_link_measure_too_large_to_hold_is_refused_with_its_size(run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The run's 201 samples x 6 links against a bound of 1000 values: the clause says why it
    # was not judged instead of allocating (ticks x links) arrays of a huge graph.
    import fctl.expect

    monkeypatch.setattr(fctl.expect, "MAX_LINK_SAMPLES", 1000)
    ((status, detail),) = _judge("expect distance error < 1", run)
    assert status == "failed"
    assert "201 samples x 6 links is more than 1,000 per-link values: not evaluated" in detail
